#include "baselines/oracle.h"

#include <cmath>

#include "core/draw_vector.h"
#include "core/error.h"
#include "core/rng.h"

namespace rbpsim::baselines {

void OracleOptions::Check() const {
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"rotation_noise_deg", rotation_noise_deg},
        {"translation_noise_m", translation_noise_m},
        {"size_noise_rel", size_noise_rel},
        {"failure_rate", failure_rate}})
    if (!std::isfinite(value) || value < 0)
      ThrowInputError("oracle: {} must be a finite number >= 0 (got {})", name, value);
  if (failure_rate > 1) ThrowInputError("oracle: failure_rate must be <= 1 (got {})", failure_rate);
  if (!std::isfinite(score)) ThrowInputError("oracle: score must be finite");
}

OracleEstimator::OracleEstimator(const OracleOptions& options) : options_(options) {
  options_.Check();
}

std::vector<PoseEstimate> OracleEstimator::Estimate(const std::vector<ObjectSample>& batch) {
  std::vector<PoseEstimate> out;
  out.reserve(batch.size());
  for (const ObjectSample& sample : batch) {
    PoseEstimate e;
    if (!sample.gt) {
      e.failure = "oracle: no ground truth";
      out.push_back(e);
      continue;
    }
    // One stream per object, so the noise does not depend on batching or order.
    Rng rng = Rng::Derive(options_.seed, {static_cast<uint64_t>(sample.frame),
                                          static_cast<uint64_t>(sample.instance)});
    if (rng.Bernoulli(options_.failure_rate)) {
      e.failure = "oracle: simulated failure";
      out.push_back(e);
      continue;
    }
    // DrawVector: the draws in a fixed order, whatever the compiler.
    const Vec3d axis = DrawVector<3>([&] { return rng.Normal(); }).normalized();
    const double angle = std::abs(rng.Normal(0.0, options_.rotation_noise_deg)) * M_PI / 180.0;
    const Vec3d dt = DrawVector<3>([&] { return rng.Normal(0.0, options_.translation_noise_m); });
    const Vec3d log_size = DrawVector<3>([&] { return rng.Normal(0.0, options_.size_noise_rel); });
    e.ok = true;
    e.score = options_.score;
    e.box = *sample.gt;
    // Perturb in the object frame: R_pred = R_gt * dR, so the geodesic error is `angle`.
    e.box.camera_from_object.R = sample.gt->camera_from_object.R * AxisAngle(axis, angle);
    e.box.camera_from_object.t += dt;
    e.box.size = sample.gt->size.cwiseProduct(log_size.array().exp().matrix());
    out.push_back(e);
  }
  return out;
}

}  // namespace rbpsim::baselines
