#pragma once
// Shape coverage: how close the nearest of K shapes that a training
// distribution produces comes to each test shape, in the NOCS frame.
//
// For each test shape: the symmetric Chamfer distance (point_set.h) to its
// nearest reference shape, the box-size ratio to the reference whose NOCS
// box is closest (max over axes of max(e_t/e_r, e_r/e_t); 1 = same aspect),
// and for laptops the gap between opening angles (degrees). The mean of the
// first is the minimum matching distance (MMD) of Achlioptas et al. (ICML
// 2018); the share of test shapes within a threshold, over the threshold, is
// the coverage curve.
//
// Randomness: shape j of a distribution draws its base shape from
// Rng::Derive(seed, {stream, category, j}), its deformation from
// Rng::Derive(seed, {stream, category, j, kDeformKey}) and its surface samples
// from Rng::Derive(seed, {stream, category, j, kSurfaceKey}); so the
// references of several augmentations share their undeformed shapes (paired),
// and results do not depend on the thread count.

#include <optional>
#include <string>
#include <vector>

#include "core/category.h"
#include "coverage/point_set.h"
#include "shapes/deform.h"
#include "shapes/shape_instance.h"

namespace rbpsim::coverage {

inline constexpr uint64_t kDeformKey = 0xdef0'0001;
inline constexpr uint64_t kSurfaceKey = 0x5afe'0001;
inline constexpr uint64_t kSecondSurfaceKey = 0x5afe'0002;  ///< the sampling-floor check

/// Where the shapes of one distribution come from (a training suite with an
/// augmentation, or one test-suite cell); deformed as scene/sampler.cc
/// deforms (scene::DeformLikeCell).
struct ShapeDistribution {
  shapes::Family family = shapes::Family::kTrain;
  /// Non-empty: shapes are these meshes (NOCS frame) of the category, in turn,
  /// instead of the generator; an empty list for a category means "generator".
  std::vector<shapes::ShapeInstance> meshes;
  shapes::DeformMode deform = shapes::DeformMode::kNone;
  shapes::DeformationOptions deform_options;  ///< ranges (scene::DeformationOptionsFor)
  /// Laptops: the lid is turned to an opening angle ~ U(lo, hi) degrees.
  std::optional<std::pair<double, double>> lid_angle_deg;
  int triangles = 6000;  ///< generator tessellation target
};

struct SamplingOptions {
  int dense_points = 8192;  ///< surface samples per shape, the k-d tree's points
  int query_points = 1024;  ///< the first samples, used as the queries of CD
  int screen_points = 32;   ///< first queries per direction that order the candidates
  /// Reference counts at which the running MMD is recorded (convergence in K);
  /// the last must equal the reference count.
  std::vector<int> prefixes;
  int floor_shapes = 8;  ///< test shapes resampled to measure the sampling floor
  void Check() const;    ///< InputError for non-positive or inconsistent counts
};

/// One shape reduced to what coverage needs.
struct ShapeSample {
  PointSet points;     ///< SamplingOptions::dense_points, NOCS frame
  Vec3d extents;       ///< NOCS bbox extents (|extents| = 1)
  double opening_deg;  ///< laptops: opening angle; NaN otherwise
};

/// Shape j of `category` from `d` (see the randomness note above).
shapes::ShapeInstance MakeShape(const ShapeDistribution& d, Category category, uint64_t seed,
                                uint64_t stream, int j);
/// `count` shapes j = 0..count-1, sampled (TBB-parallel, deterministic).
std::vector<ShapeSample> DrawShapes(const ShapeDistribution& d, Category category, uint64_t seed,
                                    uint64_t stream, int count, const SamplingOptions& options,
                                    uint64_t surface_key = kSurfaceKey);

/// max over axes of max(a_i / b_i, b_i / a_i) (>= 1).
double BoxRatio(const Vec3d& a, const Vec3d& b);

/// Nearest reference by Chamfer, exact: candidates are ordered by a partial
/// sum over the first screen_points queries per direction (a lower bound of
/// their CD), and each is abandoned as soon as its running sum reaches the
/// best CD so far. `best_at_prefix[i]` = nearest CD among refs[0, prefixes[i]).
struct Nearest {
  int index = -1;
  double chamfer = 0.0;
  std::vector<double> best_at_prefix;
};
Nearest NearestByChamfer(const ShapeSample& test, const std::vector<ShapeSample>& refs,
                         const SamplingOptions& options);

struct CategoryCoverage {
  Category category = Category::kBottle;
  int references = 0;
  std::vector<double> chamfer;        ///< per test shape: CD to the nearest reference
  std::vector<int> nearest;           ///< its index among the references
  std::vector<double> box_ratio;      ///< per test shape: smallest BoxRatio to a reference
  std::vector<double> lid_gap_deg;    ///< laptops: |opening - nearest reference opening|
  std::vector<int> prefixes;          ///< convergence in K: reference counts ...
  std::vector<double> mmd_at_prefix;  ///< ... and the MMD over the test shapes at each
  double sampling_floor = 0.0;        ///< mean CD between two samplings of the first test shapes
};

/// Compares `tests` with `refs` (both drawn with `options`); `floor_samples`
/// are second samplings of tests[0, n) (n <= tests.size()).
CategoryCoverage CompareShapes(Category category, const std::vector<ShapeSample>& refs,
                               const std::vector<ShapeSample>& tests,
                               const std::vector<ShapeSample>& floor_samples,
                               const SamplingOptions& options);

/// Share of `values` <= each threshold.
std::vector<double> ShareWithin(const std::vector<double>& values,
                                const std::vector<double>& thresholds);

}  // namespace rbpsim::coverage
