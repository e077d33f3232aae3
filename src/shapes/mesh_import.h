#pragma once
// Import of user meshes (OBJ, PLY, STL, FBX, glTF/GLB, ... anything assimp
// reads): every node's meshes are merged with their node transforms applied,
// triangulated, identical vertices joined, and the result normalized into
// the NOCS frame, so users can bring their own category models (ShapeNet,
// NOCS object models). Points and lines are dropped. The source axes are
// kept as they are: the model must already be y-up in the category's
// canonical orientation (architecture.md).

#include <optional>

#include "core/category.h"
#include "core/fs.h"
#include "shapes/shape_instance.h"

namespace rbpsim::shapes {

struct ImportOptions {
  /// Metres per file unit, used for the metric size (ShapeNet: arbitrary,
  /// NOCS real models: metres -> 1).
  double metres_per_unit = 1.0;
  void Check() const;
};

struct ImportedMesh {
  TriangleMesh mesh;                    ///< NOCS frame: bbox centred at the origin, diagonal 1
  Vec3d source_centre = Vec3d::Zero();  ///< bbox centre in file units
  double source_diag = 0.0;             ///< bbox diagonal in file units
  Vec3d size = Vec3d::Zero();           ///< metric bbox extents, metres
};

/// Throws InputError for a missing or unreadable file, a file without
/// triangles, non-finite vertices or a zero-extent mesh.
ImportedMesh ImportMesh(const fs::path& path, const ImportOptions& options = {});

/// An imported mesh as a ShapeInstance of `category` (no parameters, one part,
/// family train, no articulation) so it can be exported or deformed with A1.
ShapeInstance InstanceFromImport(const ImportedMesh& imported, Category category);

}  // namespace rbpsim::shapes
