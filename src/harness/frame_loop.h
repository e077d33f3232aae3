#pragma once
// The parallel frame loop both sources share (eval_loop.cc, eval_data.cc).

#include <tbb/task_arena.h>

#include <chrono>
#include <exception>
#include <functional>
#include <mutex>
#include <vector>

#include "core/object_sample.h"
#include "core/parallel.h"
#include "eval/record.h"
#include "harness/eval_loop.h"

namespace rbpsim::harness::internal {

using Clock = std::chrono::steady_clock;

inline double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

/// Worker count for `threads` (0 = all cores).
int WorkerCount(int threads);

/// Runs `frame_records(k, estimate)` for k in [0, count) on `threads` workers and
/// concatenates the results in frame order. `estimate` runs the estimator under
/// a lock and adds its time to `estimate_s`. The first failing frame's exception
/// (lowest k) is rethrown after the loop, so errors do not depend on scheduling.
using EstimateFn = std::function<std::vector<PoseEstimate>(const std::vector<ObjectSample>&)>;
/// `progress(done, count)` is called after each frame, serialized (may be empty).
std::vector<eval::Record> RunFrames(
    int count, int threads, PoseEstimator& estimator, double& estimate_s,
    const std::function<void(int, int)>& progress,
    const std::function<std::vector<eval::Record>(int, const EstimateFn&)>& frame_records);

/// What both sources record of a finished run: names, frame counts, shard and
/// timing. `source_key`/`source_s`: the time spent producing the frames
/// ("synthesize_s" or "read_s").
void FinishRun(const std::string& suite, const PoseEstimator& estimator, int frames_evaluated,
               int frames_total, const LoopOptions& options, const char* source_key,
               double source_s, double estimate_s, double run_s, EvalRun& run);

/// The record of a ground-truth object that got no sample.
eval::Record NotDetected(const std::string& suite, ObjectSample missing);

}  // namespace rbpsim::harness::internal
