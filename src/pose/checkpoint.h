#pragma once
// Weights in and out of PoseNet9D.
//
// * The official checkpoint (`torch.save(SelfSketchPoseNet.state_dict())`, a zip
//   archive): keys "posenet.<module path>" load into PoseNet9D; the unused
//   "seman_encoder.*" (PSPNet) keys are skipped; a "module." prefix
//   (DataParallel) is stripped; a nested {"state_dict": ...} / {"model": ...}
//   wrapper is accepted.
// * rbpsim's own checkpoint: every parameter and buffer plus the NetConfig and
//   free-form metadata (JSON), one file written atomically.

#include <map>
#include <string>
#include <vector>

#include "pose/posenet.h"

namespace rbpsim::pose {

struct LoadReport {
  std::vector<std::string> loaded;      ///< network keys filled from the file
  std::vector<std::string> skipped;     ///< seman_encoder.* keys ignored on purpose
  std::vector<std::string> missing;     ///< network keys the file lacks
  std::vector<std::string> unexpected;  ///< file keys the network does not have
  std::vector<std::string> mismatched;  ///< "key: file [a, b] vs network [c, d]"
  bool ok() const { return missing.empty() && unexpected.empty() && mismatched.empty(); }
  std::string Summary() const;
};

/// Loads an official .pth into `net`. With `strict`, any missing, unexpected or
/// mismatched key throws InputError naming the file and the keys (nothing is
/// loaded then); otherwise matching keys load and the report says what did not.
/// A missing, truncated or non-zip file throws InputError naming the file.
LoadReport LoadOfficialStateDict(PoseNet9D& net, const std::string& path, bool strict = true);

/// Every parameter and buffer of `net`, keyed as in the official state_dict
/// without the "posenet." prefix.
std::map<std::string, torch::Tensor> NamedState(PoseNet9D& net);

struct Checkpoint {
  PoseNet9D net{nullptr};
  std::map<std::string, std::string> metadata;
};

/// Writes `net` (weights + config) and `metadata` to `path` atomically.
void SaveCheckpoint(PoseNet9D& net, const std::map<std::string, std::string>& metadata,
                    const std::string& path);
/// Reads a SaveCheckpoint file and builds the network from its stored config.
/// Truncated or foreign files and wrong or missing tensors throw InputError
/// naming the file and the key.
Checkpoint LoadCheckpoint(const std::string& path);

/// Weights by file type: an rbpsim checkpoint, or else an official .pth loaded
/// strictly into a network built from `config`. The result is in eval mode.
PoseNet9D LoadWeights(const std::string& path, const NetConfig& config);

}  // namespace rbpsim::pose
