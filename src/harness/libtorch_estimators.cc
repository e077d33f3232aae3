#include "harness/libtorch_estimators.h"

#include "core/error.h"
#include "pose/rbp_pose.h"
#include "pose/torchscript_estimator.h"
#include "shapes/priors.h"

namespace rbpsim::harness {

std::unique_ptr<PoseEstimator> MakeLibTorchEstimator(const EstimatorOptions& o) {
  if (o.name.rfind("rbp:", 0) == 0) {
    pose::EstimatorOptions options;
    options.runner.config = pose::NetConfig::FromPreset(o.rbp_preset);
    options.runner.weights = o.name.substr(4);
    options.runner.threads = o.threads;
    if (options.runner.weights.empty())
      ThrowInputError("--estimator rbp:PATH: PATH (a checkpoint) is missing");
    return std::make_unique<pose::RbpPoseEstimator>(options);
  }
  if (o.name.rfind("torchscript:", 0) == 0) {
    pose::TorchscriptOptions options;
    options.path = o.name.substr(12);
    options.threads = o.threads;
    if (options.path.empty()) ThrowInputError("--estimator torchscript:PATH: PATH is missing");
    const shapes::ShapePriors priors = shapes::LoadPriors(o.priors);
    for (Category c : kAllCategories) options.priors[CategoryId(c)] = priors[c].points;
    return std::make_unique<pose::TorchscriptEstimator>(options);
  }
  ThrowInputError("--estimator {}: not an estimator of src/pose (rbp:PATH, torchscript:PATH)",
                  o.name);
}

}  // namespace rbpsim::harness
