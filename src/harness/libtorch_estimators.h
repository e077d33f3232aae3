#pragma once
// The estimators that src/pose builds (rbp:PATH, torchscript:PATH), for the
// registry of harness/estimators.h. A separate library (rbpsim_harness_libtorch)
// so that only a binary that links LibTorch carries them: its main calls
// SetLibTorchEstimatorFactory(&MakeLibTorchEstimator) before any command runs.

#include <memory>

#include "harness/estimators.h"

namespace rbpsim::harness {

/// `options.name` is rbp:PATH or torchscript:PATH (NeedsLibTorch); throws InputError
/// for a missing PATH or a bad checkpoint or model.
std::unique_ptr<PoseEstimator> MakeLibTorchEstimator(const EstimatorOptions& options);

}  // namespace rbpsim::harness
