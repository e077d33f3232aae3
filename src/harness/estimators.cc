#include "harness/estimators.h"

#include <array>

#include "core/error.h"
#include "harness/exec_estimator.h"
#include "shapes/priors.h"

namespace rbpsim::harness {
namespace {

// Set once by a binary's main before any command runs (SetLibTorchEstimatorFactory).
LibTorchEstimatorFactory g_libtorch_factory = nullptr;

}  // namespace

bool NeedsLibTorch(const std::string& name) {
  return name.rfind("rbp:", 0) == 0 || name.rfind("torchscript:", 0) == 0;
}

void SetLibTorchEstimatorFactory(LibTorchEstimatorFactory factory) { g_libtorch_factory = factory; }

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
  if (NeedsLibTorch(o.name)) {
    if (g_libtorch_factory == nullptr) {
      ThrowInputError(
          "--estimator {}: needs LibTorch, which this binary does not link (rbpsim-torch does; a "
          "build with RBPSIM_WITH_TORCH=OFF has none)",
          o.name);
    }
    return g_libtorch_factory(o);
  }
  if (o.name.rfind("exec:", 0) == 0)
    return std::make_unique<ExecEstimator>(ExecOptions{o.name.substr(5), o.exec_timeout_s});
  ThrowInputError(
      "--estimator {}: unknown (use oracle, icp, rbp:PATH, torchscript:PATH or "
      "exec:COMMAND)",
      o.name);
}

}  // namespace rbpsim::harness
