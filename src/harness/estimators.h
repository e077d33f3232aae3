#pragma once
// The estimator registry: an estimator from its name on the command line.
//
//   name          estimator                                  needs
//   oracle        ground truth + configured noise            nothing
//   icp           shape prior + Umeyama ICP                  priors folder
//   rbp:PATH      RBP-Pose from a checkpoint                 a LibTorch build
//   torchscript:PATH  a user's torch.jit.save model          a LibTorch build, priors folder
//                     (contract: pose/torchscript_estimator.h)
//   exec:COMMAND  a child process speaking JSON lines        /bin/sh (harness/exec_estimator.h)
//
// rbp: and torchscript: are built by src/pose, which links LibTorch. This
// library does not link it, so that a binary without LibTorch (rbpsim, which
// starts in milliseconds) can run the others: a binary linked with src/pose
// (rbpsim-torch) installs harness/libtorch_estimators.h's factory at start-up,
// and without it those names are rejected with exit 2.

#include <memory>
#include <string>

#include "baselines/icp.h"
#include "baselines/oracle.h"
#include "core/object_sample.h"

namespace rbpsim::harness {

struct EstimatorOptions {
  std::string name = "oracle";  ///< oracle | icp | rbp:PATH | torchscript:PATH | exec:COMMAND
  std::string priors = "assets/priors";  ///< shape priors folder (icp, torchscript)
  double exec_timeout_s = 60;            ///< exec: seconds per request
  std::string rbp_preset = "cpu";        ///< network preset of an rbp:PATH checkpoint
  int threads = 2;                       ///< LibTorch threads of rbp (0 = all cores)
  baselines::OracleOptions oracle;
  baselines::IcpOptions icp;
  /// Throws InputError on bad oracle or icp options.
  void Check() const;
};

/// Throws InputError for an unknown name, a missing file, or rbp: without LibTorch.
std::unique_ptr<PoseEstimator> MakeEstimator(const EstimatorOptions& options);

/// Whether `name` is an estimator that src/pose builds (rbp:PATH, torchscript:PATH).
bool NeedsLibTorch(const std::string& name);

/// What MakeEstimator calls for those names; null (the default) rejects them.
using LibTorchEstimatorFactory = std::unique_ptr<PoseEstimator> (*)(const EstimatorOptions&);
void SetLibTorchEstimatorFactory(LibTorchEstimatorFactory factory);

}  // namespace rbpsim::harness
