// The dataset source when the binary is built without the dataset module.

#include "core/error.h"
#include "harness/eval_loop.h"

namespace rbpsim::harness {

DatasetLayout DetectDataLayout(const std::string& data, const std::string&, const std::string&) {
  ThrowInputError("--data {}: this binary was built without the dataset module", data);
}

EvalRun EvaluateDataset(const DatasetLayout& layout, PoseEstimator&, const LoopOptions&) {
  ThrowInputError("--data {}: this binary was built without the dataset module", layout.name);
}

}  // namespace rbpsim::harness
