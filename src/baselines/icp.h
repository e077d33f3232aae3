#pragma once
// The `icp` baseline: a classical, training-free reference row for the reports.
// It fits the category's mean shape prior, scaled to the category's mean size,
// to the observed points with point-to-point ICP (Besl & McKay, PAMI 1992) whose
// alignment step is Umeyama's similarity transform (Umeyama, PAMI 1991), so it
// estimates one isotropic scale as well. Several initial rotations (the 24
// rotations of the cube) are each refined briefly on a subsample; the best few
// are refined fully. Candidates are ranked by a two-way cost (icp.cc
// SelectionCost): the trimmed residual plus how far the camera-facing half of
// the fitted model lies from the observed points.
//
// Correspondences go observed -> model (each observed point to its nearest model
// point, k-d tree), which suits a partial view of a complete model.
// Output: R, t of the NOCS frame in the camera, size = mean_size * scale, and
// score = 1 / (1 + RMS residual in cm).

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/category.h"
#include "core/object_sample.h"

namespace rbpsim::baselines {

class KdTree;

struct IcpOptions {
  int min_points = 32;     ///< fewer observed points: failure "too few points"
  int max_points = 256;    ///< observed points used in the fine stage (strided subsample)
  int coarse_points = 64;  ///< points used to rank the initial rotations
  int coarse_iterations = 15;
  int refine_top = 6;  ///< initial rotations refined fully
  int max_iterations = 30;
  double tolerance = 1e-6;         ///< stop when the mean squared residual improves less (relative)
  double min_scale = 0.5;          ///< scale relative to the mean size is clamped to
  double max_scale = 2.0;          ///< [min_scale, max_scale]
  double inlier_fraction = 0.9;    ///< closest correspondences kept in each alignment
  double truncation_m = 0.02;      ///< cap of the model -> observed term of the selection cost
  double visibility_weight = 1.0;  ///< weight of that term (0: rank by residual alone)
  void Check() const;              ///< throws InputError on inconsistent values
};

/// Per-category model: prior points in the centred NOCS frame ({M,3}, diagonal
/// 1, as shapes::CategoryPrior) and the mean metric size (m).
struct IcpCategoryModel {
  Points3f nocs_points;
  Vec3d mean_size = Vec3d::Ones();
};

class IcpEstimator : public PoseEstimator {
 public:
  /// Throws InputError when a model is empty or its mean size is not positive.
  IcpEstimator(const std::array<IcpCategoryModel, kNumCategories>& models,
               const IcpOptions& options = {});
  ~IcpEstimator() override;
  std::string Name() const override { return "icp"; }
  std::vector<PoseEstimate> Estimate(const std::vector<ObjectSample>& batch) override;
  /// One sample (what Estimate does per element).
  PoseEstimate EstimateOne(const ObjectSample& sample) const;

 private:
  struct Model;
  std::array<std::unique_ptr<Model>, kNumCategories> models_;
  IcpOptions options_;
};

/// The 24 proper rotations of the cube (the octahedral group), identity first.
std::vector<Mat3d> CubeRotations();

}  // namespace rbpsim::baselines
