#pragma once
// Mean shape priors (M points per category in the NOCS frame) and mean
// sizes, as RBP-Pose / SPD use them (rbp_pose_reference.md §3: the official
// prior is a (6, 1024, 3) array in NOCS, index = 0-based category).
//
// Correspondence: a category's generator meshes every instance with the same
// topology (mesh_builder.h), so vertex i is the same point of the shared
// surface parameterization (profile index x angle, box lattice cell, tube
// ring x angle) in every instance. The prior averages the NOCS vertex
// positions of many train-family instances vertex by vertex, renormalizes the
// mean mesh into the NOCS frame, then samples M points on it (area-weighted
// candidates, then farthest-point sampling), so the points cover the mean
// surface evenly. Mean size = mean of the instances' metric sizes.
//
// On disk (assets/priors/, written by `rbpsim priors`):
//   mean_points.npy  float32 little-endian, shape (6, M, 3), C order, centred
//                    NOCS coordinates (NOCS coordinate = p + 0.5)
//   mean_sizes.json  per category: mean_size_m (x, y, z), num_instances, the
//                    REAL275 mean size for comparison, and the build settings
//   README.md        this description

#include <array>
#include <cstdint>

#include "core/category.h"
#include "core/fs.h"
#include "core/types.h"

namespace rbpsim::shapes {

struct PriorBuildOptions {
  int instances_per_category = 256;  ///< train-family instances averaged
  int num_points = 1024;             ///< M
  int target_triangles = 6000;       ///< tessellation of the averaged meshes
  uint64_t seed = 2022;              ///< instance i of category c uses Rng::Derive(seed, {c, i})
  void Check() const;
};

struct CategoryPrior {
  Points3f points;                  ///< {M,3} centred NOCS coordinates
  Vec3d mean_size = Vec3d::Zero();  ///< metres
  int num_instances = 0;
};

struct ShapePriors {
  std::array<CategoryPrior, kNumCategories> categories;
  PriorBuildOptions build;  ///< how they were built (as recorded in mean_sizes.json)
  const CategoryPrior& operator[](Category c) const { return categories[CategoryId(c)]; }
};

ShapePriors BuildPriors(const PriorBuildOptions& options = {});

/// Writes mean_points.npy, mean_sizes.json and README.md into the existing
/// folder `dir` (use a StagingDir to replace a folder atomically).
void SavePriors(const ShapePriors& priors, const fs::path& dir);

/// Reads a folder written by SavePriors. Throws InputError naming the file
/// when a file is missing or malformed (wrong dtype or shape, non-finite values).
ShapePriors LoadPriors(const fs::path& dir);

}  // namespace rbpsim::shapes
