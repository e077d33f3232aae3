#pragma once
// The scene-backed training sample source (pose::SampleSource): frames of a
// scene suite are synthesised on the fly (renderer + sensor and mask models,
// no disk) and their detected objects become training samples with ground
// truth, per-point NOCS, model points and the laptop articulation. The app
// wires it into the trainer so that src/pose never sees scene or renderer.
//
// The stream: frames first_frame, first_frame + 1, ... (wrapping at the
// suite's NumFrames()), objects in ExtractSamples order; a call to Next(n)
// consumes whole frames and drops what is left of the last one, so the
// state is just the next frame index. Frames are synthesised in parallel
// (TBB) in chunks; a chunk's unused frames are kept for the next call, which
// changes nothing but speed.

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "pose/sample_source.h"
#include "scene/synthesis.h"

namespace rbpsim::app {

class SceneSampleSource : public pose::SampleSource {
 public:
  /// `model_points`: surface points per object for the Chamfer term.
  SceneSampleSource(scene::Suite suite, int64_t first_frame = 0, int model_points = 1024,
                    int chunk_frames = 4);
  std::string Describe() const override;
  std::vector<pose::TrainSample> Next(int count) override;
  std::string State() const override;
  void Restore(const std::string& state) override;

  /// Samples of one frame (exposed for tests and the benchmark).
  std::vector<pose::TrainSample> FrameSamples(int64_t frame) const;

 private:
  scene::FrameSynthesizer synth_;
  int model_points_;
  int chunk_frames_;
  int64_t next_frame_;
  std::deque<std::vector<pose::TrainSample>> ready_;  // frames next_frame_, next_frame_ + 1, ...
};

}  // namespace rbpsim::app

namespace rbpsim::app {

/// `rbpsim bench` figures of training (cmd_train.cc): the scene source's
/// production rate and one trainer step (forward + backward + Ranger, cpu
/// preset) at `batch`, median over `steps` steps after one warm-up step.
struct TrainBenchResult {
  double samples_per_s = 0;  ///< scene source incl. model points, threads as set
  double frames_per_s = 0;
  double source_cpu_s_per_sample = 0;  ///< process CPU time per sample (robust to a shared host)
  double step_s = 0;                   ///< median forward + backward + step
  double step_s_min = 0;
  double step_cpu_s_min = 0;  ///< process CPU time of the cheapest step
  int threads = 0;            ///< the workers both ran on (TBB and LibTorch intra-op)
};
/// Times `steps` trainer steps of `stage` at `batch` and the scene source's data
/// rate (after one warm-up chunk, as the first step is not timed either), both on
/// `threads` workers (0 = all cores), in wall and process CPU time; `reference_gcn`: the trainer's
/// 3D-GCN layers are the reference modules instead of the fused ones (TrainOptions).
TrainBenchResult MeasureTraining(const std::string& suite_path, int stage, int batch, int steps,
                                 int threads, bool reference_gcn = false);

}  // namespace rbpsim::app
