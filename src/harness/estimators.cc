#include "harness/estimators.h"

#include <array>

#include "core/error.h"
#include "harness/exec_estimator.h"
#include "shapes/priors.h"
#ifdef RBPSIM_HARNESS_HAVE_POSE
#include "pose/rbp_pose.h"
#include "pose/torchscript_estimator.h"
#endif

namespace rbpsim::harness {

void EstimatorOptions::Check() const {
  oracle.Check();
  icp.Check();
}

std::unique_ptr<PoseEstimator> MakeEstimator(const EstimatorOptions& o) {
  if (o.name == "oracle") return std::make_unique<baselines::OracleEstimator>(o.oracle);
  if (o.name == "icp") {
    const shapes::ShapePriors priors = shapes::LoadPriors(o.priors);
    std::array<baselines::IcpCategoryModel, kNumCategories> models;
    for (Category c : kAllCategories)
      models[CategoryId(c)] = {priors[c].points, priors[c].mean_size};
    return std::make_unique<baselines::IcpEstimator>(models, o.icp);
  }
  if (o.name.rfind("rbp:", 0) == 0) {
#ifdef RBPSIM_HARNESS_HAVE_POSE
    pose::EstimatorOptions options;
    options.runner.config = pose::NetConfig::FromPreset(o.rbp_preset);
    options.runner.weights = o.name.substr(4);
    options.runner.threads = o.threads;
    if (options.runner.weights.empty())
      ThrowInputError("--estimator rbp:PATH: PATH (a checkpoint) is missing");
    return std::make_unique<pose::RbpPoseEstimator>(options);
#else
    ThrowInputError(
        "--estimator {}: this binary was built without LibTorch (RBPSIM_WITH_TORCH=OFF)", o.name);
#endif
  }
  if (o.name.rfind("torchscript:", 0) == 0) {
#ifdef RBPSIM_HARNESS_HAVE_POSE
    pose::TorchscriptOptions options;
    options.path = o.name.substr(12);
    options.threads = o.threads;
    if (options.path.empty()) ThrowInputError("--estimator torchscript:PATH: PATH is missing");
    const shapes::ShapePriors priors = shapes::LoadPriors(o.priors);
    for (Category c : kAllCategories) options.priors[CategoryId(c)] = priors[c].points;
    return std::make_unique<pose::TorchscriptEstimator>(options);
#else
    ThrowInputError(
        "--estimator {}: this binary was built without LibTorch (RBPSIM_WITH_TORCH=OFF)", o.name);
#endif
  }
  if (o.name.rfind("exec:", 0) == 0)
    return std::make_unique<ExecEstimator>(ExecOptions{o.name.substr(5), o.exec_timeout_s});
  ThrowInputError(
      "--estimator {}: unknown (use oracle, icp, rbp:PATH, torchscript:PATH or "
      "exec:COMMAND)",
      o.name);
}

}  // namespace rbpsim::harness
