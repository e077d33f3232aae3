#include "harness/frame_loop.h"

#include <algorithm>
#include <atomic>
#include <cmath>

namespace rbpsim::harness::internal {

int WorkerCount(int threads) { return threads > 0 ? threads : tbb::info::default_concurrency(); }

void FinishRun(const std::string& suite, const PoseEstimator& estimator, int frames_evaluated,
               int frames_total, const LoopOptions& options, const char* source_key,
               double source_s, double estimate_s, double run_s, EvalRun& run) {
  run.info.suite = suite;
  run.info.estimator = estimator.Name();
  run.info.num_frames = frames_evaluated;
  run.shard = options.shard;
  run.frames_total = frames_total;
  run.info.timing = {{source_key, source_s},
                     {"estimate_s", estimate_s},
                     {"run_wall_s", run_s},
                     {"objects_per_s", run.records.size() / std::max(run_s, 1e-9)},
                     {"threads", static_cast<double>(WorkerCount(options.threads))}};
}

std::vector<eval::Record> RunFrames(
    int count, int threads, PoseEstimator& estimator, double& estimate_s,
    const std::function<void(int, int)>& progress,
    const std::function<std::vector<eval::Record>(int, const EstimateFn&)>& frame_records) {
  std::vector<std::vector<eval::Record>> per_frame(count);
  std::vector<std::exception_ptr> errors(count);
  std::atomic<int64_t> estimate_ns{0};
  std::mutex estimator_mutex;  // estimators need not be thread-safe
  std::mutex progress_mutex;
  int done = 0;
  const EstimateFn estimate = [&](const std::vector<ObjectSample>& samples) {
    std::lock_guard<std::mutex> lock(estimator_mutex);
    const auto t0 = Clock::now();
    std::vector<PoseEstimate> estimates = estimator.Estimate(samples);
    const int64_t ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
    estimate_ns += ns;
    // Batched estimators share the batch's time evenly among its objects.
    for (PoseEstimate& e : estimates)
      if (std::isnan(e.latency_ms)) e.latency_ms = ns * 1e-6 / estimates.size();
    return estimates;
  };
  tbb::task_arena arena(WorkerCount(threads));
  arena.execute([&] {
    ParallelFor(0, count, [&](int frame) {
      try {
        per_frame[frame] = frame_records(frame, estimate);
      } catch (...) {
        errors[frame] = std::current_exception();
      }
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, count);
      }
    });
  });
  for (const std::exception_ptr& error : errors)
    if (error) std::rethrow_exception(error);
  std::vector<eval::Record> records;
  for (auto& frame : per_frame)
    for (auto& r : frame) records.push_back(std::move(r));
  estimate_s = estimate_ns * 1e-9;
  return records;
}

eval::Record NotDetected(const std::string& suite, ObjectSample missing) {
  PoseEstimate none;
  none.failure = "not detected (no mask or no valid depth)";
  return eval::MakeRecord(suite, missing, none);
}

}  // namespace rbpsim::harness::internal
