#pragma once
// BOP model files: binary PLY in millimetres and the models_info.json entry
// (diameter, extent, symmetries) of one object.

#include <nlohmann/json.hpp>
#include <string>

#include "core/category.h"
#include "core/mesh.h"

namespace rbpsim::dataset {

/// Binary little-endian PLY of `mesh` scaled by `scale_to_mm` (vertex x, y, z
/// float; faces as uchar-count int lists), the layout bop_toolkit's inout.load_ply reads.
std::string EncodePly(const TriangleMesh& mesh, double scale_to_mm);
/// Reads what EncodePly writes (and ASCII PLY with x y z first); throws InputError.
TriangleMesh DecodePly(const std::string& bytes, const std::string& what);

/// models_info entry of a mesh in mm: diameter (max vertex distance, exact for
/// <= 400 vertices, else over an even subsample plus the bbox extremes:
/// within ~1 %), min_x/y/z, size_x/y/z, and the category's rotational
/// symmetries in the NOCS frame: bottle and bowl continuous about y; can
/// continuous about y plus the discrete half turn about x; others none
/// (mug and laptop are mirror-symmetric only, which BOP cannot express).
nlohmann::json ModelInfo(const TriangleMesh& mesh_mm, Category category);

}  // namespace rbpsim::dataset
