#include "harness/eval_loop.h"

#include <algorithm>
#include <atomic>

#include "core/error.h"
#include "harness/frame_loop.h"
#include "scene/synthesis.h"

namespace rbpsim::harness {
namespace {

using internal::Clock;
using internal::Seconds;

// Records of one frame: one per ground-truth object, in object order.
std::vector<eval::Record> FrameRecords(const scene::Observation& obs,
                                       const std::vector<ObjectSample>& samples,
                                       const std::vector<PoseEstimate>& estimates,
                                       const std::string& suite) {
  std::vector<eval::Record> records;
  for (const scene::ObjectTruth& t : obs.objects) {
    size_t k = 0;
    while (k < samples.size() && samples[k].instance != t.instance_id) ++k;
    if (k < samples.size()) {
      records.push_back(eval::MakeRecord(suite, samples[k], estimates[k]));
      continue;
    }
    records.push_back(internal::NotDetected(suite, scene::SampleFromTruth(obs, t)));
  }
  return records;
}

}  // namespace

void LoopOptions::Check() const {
  if (frames < 0) ThrowInputError("--frames must be >= 0 (got {})", frames);
  if (threads < 0) ThrowInputError("--threads must be >= 0 (got {})", threads);
  shard.Check();
  if (examples.fixed < 0 || examples.worst < 0)
    ThrowInputError("--examples must be >= 0 (got {})", std::min(examples.fixed, examples.worst));
}

EvalRun EvaluateSuite(const scene::Suite& suite, PoseEstimator& estimator,
                      const LoopOptions& options) {
  options.Check();
  const auto t_start = Clock::now();
  const scene::FrameSynthesizer synthesizer(suite);
  const int num_frames = options.frames > 0 ? std::min(options.frames, synthesizer.NumFrames())
                                            : synthesizer.NumFrames();
  scene::SampleOptions sample_options;
  sample_options.use_detected_masks = !options.gt_masks;

  const std::vector<int> frames = options.shard.Frames(num_frames);

  std::atomic<int64_t> synth_ns{0};
  double estimate_s = 0.0;
  EvalRun run;
  run.records = internal::RunFrames(
      static_cast<int>(frames.size()), options.threads, estimator, estimate_s, options.progress,
      [&](int i, const internal::EstimateFn& estimate) {
        const int frame = frames[i];
        const auto t0 = Clock::now();
        const scene::Observation obs = synthesizer.Synthesize(frame);
        const std::vector<ObjectSample> samples = scene::ExtractSamples(obs, sample_options);
        synth_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
        return FrameRecords(obs, samples, estimate(samples), suite.name);
      });
  const double run_s = Seconds(t_start);
  run.info.seed = suite.seed;
  internal::FinishRun(suite.name, estimator, static_cast<int>(frames.size()), num_frames, options,
                      "synthesize_s", synth_ns * 1e-9, estimate_s, run_s, run);
  // Not for one shard: the worst objects are the whole run's, and a merge has
  // no frames to draw them on.
  if (options.shard.count == 1 && (options.examples.fixed > 0 || options.examples.worst > 0)) {
    const auto t_examples = Clock::now();
    ExampleOptions examples = options.examples;
    examples.threads = internal::WorkerCount(options.threads);
    run.examples = RenderExampleFrames(synthesizer, run.records, examples);
    run.info.timing["examples_s"] = Seconds(t_examples);
  }
  return run;
}

}  // namespace rbpsim::harness
