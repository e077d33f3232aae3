#pragma once
// The `oracle` estimator: ground truth perturbed by configured noise. It needs
// nothing but core and calibrates the metrics and the report: with zero noise
// every metric is 100; with rotation noise sigma the fraction of objects within
// theta degrees is erf(theta / (sigma sqrt 2)) (the perturbation angle is
// |N(0, sigma)| about a uniformly random axis).

#include <cstdint>
#include <string>
#include <vector>

#include "core/object_sample.h"

namespace rbpsim::baselines {

struct OracleOptions {
  double rotation_noise_deg = 0.0;   ///< angle ~ |N(0, sigma)| about a uniform random axis
  double translation_noise_m = 0.0;  ///< per-axis N(0, sigma), camera frame
  double size_noise_rel = 0.0;       ///< per axis s * exp(N(0, sigma))
  double failure_rate = 0.0;         ///< probability of "oracle: simulated failure"
  double score = 1.0;                ///< score of every estimate
  uint64_t seed = 0;                 ///< object noise from Rng::Derive(seed, {frame, instance})
  /// Throws InputError when a value is negative / not finite or failure_rate > 1.
  void Check() const;
};

class OracleEstimator : public PoseEstimator {
 public:
  explicit OracleEstimator(const OracleOptions& options = {});
  std::string Name() const override { return "oracle"; }
  /// Samples without ground truth fail with "oracle: no ground truth".
  std::vector<PoseEstimate> Estimate(const std::vector<ObjectSample>& batch) override;

 private:
  OracleOptions options_;
};

}  // namespace rbpsim::baselines
