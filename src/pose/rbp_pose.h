#pragma once
// Torch-free entry points to the RBP-Pose network, for src/app and other
// modules (only src/pose includes torch headers):
//  * PoseNetRunner: one network, raw outputs under the official names;
//  * RbpPoseEstimator: the core PoseEstimator interface (batched, eval mode,
//    NoGradGuard, inference path only).

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/object_sample.h"
#include "pose/net_config.h"
#include "pose/pool_subset.h"

namespace rbpsim::pose {

/// Raw network outputs for one object (official names) and the final 9-DoF box.
struct RawPoseOutput {
  Vec3d p_green_R, p_red_R;  ///< unit y / x axis estimates, camera frame
  double f_green_R = 0, f_red_R = 0;
  Vec3d Pred_T, Pred_s;  ///< metres
  Box9D box;         ///< R from the confidence-weighted orthogonalisation, t = Pred_T, s = Pred_s
  double score = 0;  ///< f_green for y-symmetric categories, else sqrt(f_green · f_red)
};

struct RunnerOptions {
  NetConfig config = NetConfig::Paper();
  /// An rbpsim checkpoint or an official .pth; empty = fresh random weights
  /// (from `init_seed`), for benchmarks and tests.
  std::string weights;
  uint64_t init_seed = 0;
  PoolMode pool = PoolMode::kStrided;
  uint64_t seed = 0;  ///< pooling subsets (kRandom) derive from (seed, frame, instance)
  bool fast = true;   ///< fused inference path; false = reference (autograd-capable) modules
  int threads = 0;    ///< LibTorch intra-op threads; 0 = leave as is
  void Check() const;
};

class PoseNetRunner {
 public:
  explicit PoseNetRunner(const RunnerOptions& options);
  ~PoseNetRunner();
  PoseNetRunner(PoseNetRunner&&) noexcept;

  const RunnerOptions& options() const;
  /// Each cloud must have config.num_points rows (metres, camera frame).
  /// `keys[i]` = (frame, instance) seeds object i's pooling subsets; empty = (0, i).
  /// Stage timings (ms) accumulate into `stage_ms` when given.
  std::vector<RawPoseOutput> Run(const std::vector<Points3f>& clouds,
                                 const std::vector<Category>& categories,
                                 const std::vector<std::pair<int, int>>& keys = {},
                                 std::map<std::string, double>* stage_ms = nullptr);
  /// Number of learnable parameters (all branches) and of the inference path.
  int64_t ParameterCount(bool inference_only) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Inference latency of a runner on random clouds (for `rbpsim bench`).
struct LatencyResult {
  double ms_per_object = 0;                   ///< median over repeats of (batch time / batch)
  std::map<std::string, double> stage_share;  ///< fraction of the time per stage (fast path)
};
LatencyResult MeasureLatency(const RunnerOptions& options, int batch, int repeats);

/// Best-of-`repeats` wall time (ms) of one training step at `batch`: Forward
/// with the prior branch (and the face branch when asked), a loss over every
/// output, backward and an Adam step; the 3D-GCN layers are the fused ones with
/// hand-written backward (the trainer's) or, with `reference_gcn`, the reference modules.
double MeasureTrainStepMs(const NetConfig& config, int batch, bool face_branch, int repeats,
                          bool reference_gcn = false);

struct EstimatorOptions {
  RunnerOptions runner;
  int batch_size = 8;   ///< objects per forward pass
  int min_points = 32;  ///< fewer observed points → failure "too few points"
  void Check() const;
};

class RbpPoseEstimator : public PoseEstimator {
 public:
  explicit RbpPoseEstimator(const EstimatorOptions& options);
  ~RbpPoseEstimator() override;
  std::string Name() const override;
  /// Samples whose point count differs from N are resampled (seeded by
  /// (seed, frame, instance)); samples with < min_points points fail.
  std::vector<PoseEstimate> Estimate(const std::vector<ObjectSample>& batch) override;

 private:
  EstimatorOptions options_;
  PoseNetRunner runner_;
};

}  // namespace rbpsim::pose
