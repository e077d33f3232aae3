#pragma once
// `exec:COMMAND`: an estimator in any language, as a long-running child process
// (`/bin/sh -c COMMAND`) that speaks JSON lines: one request per object on its
// stdin, one answer per request on its stdout, in order. Its stderr is ours.
//
//   request: {"id": 7, "frame": 3, "instance": 2, "category": "mug", "category_id": 5,
//             "points": [[x, y, z], ...]}          N >= 1 points, metres, camera frame
//   answer:  {"id": 7, "R": [[r00, r01, r02], [r10, ...], [r20, ...]],
//             "t": [x, y, z], "s": [sx, sy, sz], "score": 0.9}
//        or  {"id": 7, "failure": "why there is no estimate"}
//   R: camera_from_object rotation (p_cam = R p_obj + t), rows as lists; t: metres,
//   centre of the object's NOCS box in the camera frame; s: metres, full box
//   extents along the object's x, y, z; score optional (default 1). Keys other
//   than these are ignored. The child ends when its stdin closes.
//
// A child that exits, does not answer within the timeout, or answers anything
// else (not JSON, another id, missing or non-numeric fields, an R that is not a
// rotation) throws InputError naming the command and the object; the child and
// its process group are then killed. Each object's latency is the time from
// writing its request to reading its answer.

#include <memory>
#include <string>
#include <vector>

#include "core/object_sample.h"

namespace rbpsim::harness {

struct ExecOptions {
  std::string command;    ///< passed to /bin/sh -c
  double timeout_s = 60;  ///< per request (write + answer)
};

class ExecEstimator : public PoseEstimator {
 public:
  /// Starts the child. Throws InputError when it cannot be started.
  explicit ExecEstimator(const ExecOptions& options);
  /// Closes the child's stdin, waits up to 2 s for it to exit, then kills it.
  ~ExecEstimator() override;
  std::string Name() const override;  ///< "exec:<command>"
  std::vector<PoseEstimate> Estimate(const std::vector<ObjectSample>& batch) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The request line of one object (without the newline); `id` counts requests.
std::string ExecRequest(int64_t id, const ObjectSample& sample);

/// Parses an answer line to request `id`; throws InputError "`where`: what" when
/// it breaks the protocol.
PoseEstimate ParseExecAnswer(const std::string& line, int64_t id, const std::string& where);

}  // namespace rbpsim::harness
