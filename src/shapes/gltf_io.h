#pragma once
// .glb export and import of shape instances (tinygltf). One mesh with one
// triangle primitive per part (all sharing one POSITION accessor, float32,
// NOCS frame), on one node whose `extras.rbpsim` holds the metadata written
// by InstanceMetadata: category, family, parameter names and values, metric
// scale and size, deformation record, laptop articulation, triangle count.
// The file passes the Khronos glTF validator (tests/shapes/gltf_io_test.cc).
// Faces are stored grouped by part; generated instances already are, so a
// round trip returns the same vertices, faces and parts.

#include <nlohmann/json.hpp>
#include <string>

#include "core/fs.h"
#include "shapes/shape_instance.h"

namespace rbpsim::shapes {

/// The metadata object stored in extras.rbpsim (also used for manifests).
nlohmann::json InstanceMetadata(const ShapeInstance& instance);

/// Fills everything but mesh and face_part from InstanceMetadata output.
/// Throws InputError (prefixed with `what`) on missing or malformed fields.
void ParseInstanceMetadata(const nlohmann::json& meta, const std::string& what,
                           ShapeInstance* instance);

/// The .glb bytes of an instance (deterministic: same instance, same bytes).
std::string EncodeGlb(const ShapeInstance& instance);
/// Writes EncodeGlb atomically (WriteFileAtomic).
void WriteGlb(const fs::path& path, const ShapeInstance& instance);

/// Reads a .glb written by WriteGlb. Throws InputError for a missing or
/// malformed file, a file without rbpsim metadata (use ImportMesh for other
/// models), an empty mesh or non-finite vertices.
ShapeInstance ReadGlb(const fs::path& path);
ShapeInstance DecodeGlb(const std::string& bytes, const std::string& what);

}  // namespace rbpsim::shapes
