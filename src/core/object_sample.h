#pragma once
// The object-level hand-off between modules (architecture.md): `scene` makes
// ObjectSamples from rendered frames, `pose` trains and infers on them, `eval`
// scores the estimates. Plain data, so the network can be tested without
// Embree and the renderer without torch.

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/category.h"
#include "core/pose.h"
#include "core/types.h"

namespace rbpsim {

struct ObjectSample {
  int frame = -1;     ///< frame index within its suite or dataset
  int instance = -1;  ///< instance id within the frame (1-based, as in masks)
  Category category = Category::kBottle;
  Points3f points;  ///< {N,3} observed points, metres, camera frame
  /// Ground truth, when known: pose of the NOCS frame in the camera and metric size.
  std::optional<Box9D> gt;
  Points3f nocs;               ///< {N,3} per-point NOCS coordinates in [0,1]^3 (empty when unknown)
  bool handle_visible = true;  ///< mugs only: is the handle visible in this view
  /// Factor values of the sweep cell this object belongs to ("noise_level" -> "0.5",
  /// "family" -> "heldout"); numbers are written with fmt's shortest round-trip form.
  std::map<std::string, std::string> factors;
};

/// One estimator output per input sample.
struct PoseEstimate {
  bool ok = false;      ///< false: no estimate, `failure` says why
  std::string failure;  ///< e.g. "too few points (12 < 32)"
  Box9D box;            ///< predicted pose and metric size
  double score = 0.0;   ///< detection/confidence score used to rank predictions for AP
  /// Wall time the estimator spent on this object (ms). Estimators that time
  /// each object (exec:) set it; otherwise the harness divides the batch's time
  /// evenly. NaN = not measured.
  double latency_ms = std::numeric_limits<double>::quiet_NaN();
};

/// Estimators share this interface (RBP-Pose, icp, oracle). Implementations may
/// batch internally; the output has one entry per input, in order.
class PoseEstimator {
 public:
  virtual ~PoseEstimator() = default;
  virtual std::string Name() const = 0;
  virtual std::vector<PoseEstimate> Estimate(const std::vector<ObjectSample>& batch) = 0;
};

}  // namespace rbpsim
