// `rbpsim bench` section "train": a trainer step and the scene source's data rate.

#include <fmt/format.h>

#include <algorithm>
#include <utility>

#include "app/bench.h"
#include "app/train_source.h"

namespace rbpsim::app {
namespace {

// Issue 7: one trainer step (forward + backward + Ranger, every loss of the
// stage) at batch 32 with the cpu preset, and the scene source's data rate on
// scenes/train.yaml; the source keeps up when samples/s >= 32 / step time.
void TrainSection(const BenchContext& context, BenchTable* table) {
  const int steps = std::max(2, std::min(context.repeats, 5));
  double fastest_step_s = 0, samples_per_s = 0, fastest_step_cpu_s = 0, source_cpu_s = 0;
  // The trainer's fused 3D-GCN layers, and stage 1 once more through the
  // reference modules (the step time before the fused backward) for the ratio.
  for (auto [stage, reference] : {std::pair{1, false}, {2, false}, {1, true}}) {
    const TrainBenchResult r =
        MeasureTraining("scenes/train.yaml", stage, 32, steps, context.threads, reference);
    table->Add(
        "train",
        fmt::format("stage {} step B=32 cpu preset{}", stage,
                    reference ? " (reference 3D-GCN)" : ""),
        r.threads, r.step_s, "s",
        fmt::format("median of {} (min {:.3f}); forward + backward + Ranger", steps, r.step_s_min));
    if (reference) continue;  // the source's rate and the fastest step are the trainer's path
    if (stage == 1) {
      samples_per_s = r.samples_per_s;
      source_cpu_s = r.source_cpu_s_per_sample;
      table->Add("train", "scene source (train.yaml)", r.threads, r.samples_per_s, "samples/s",
                 fmt::format("{:.2f} frames/s; {:.1f} cpu-ms per sample (after a warm-up chunk)",
                             r.frames_per_s, 1e3 * r.source_cpu_s_per_sample));
    }
    fastest_step_s = stage == 1 ? r.step_s_min : std::min(fastest_step_s, r.step_s_min);
    fastest_step_cpu_s =
        stage == 1 ? r.step_cpu_s_min : std::min(fastest_step_cpu_s, r.step_cpu_s_min);
  }
  // Issue 15: the source should deliver twice what the fastest step consumes.
  const double consumed = 32 / fastest_step_s;
  table->Add("train", "source / fastest step's demand", context.threads, samples_per_s / consumed,
             "x",
             fmt::format("fastest step {:.3f} s consumes {:.1f} samples/s (target >= 2)",
                         fastest_step_s, consumed));
  // The same in CPU time (process CPU clock): what a shared host does not
  // distort, and what counts when source and trainer share the cores.
  table->Add("train", "source / fastest step's demand (cpu)", context.threads,
             fastest_step_cpu_s / (32 * source_cpu_s), "x",
             fmt::format("fastest step {:.3f} cpu-s per 32 samples, source {:.3f} cpu-s per 32",
                         fastest_step_cpu_s, 32 * source_cpu_s));
}

}  // namespace

void AddTrainBench(BenchSections* sections) {
  sections->push_back(
      {"train", "trainer step at batch 32 (cpu preset) and scene data rate", TrainSection});
}

}  // namespace rbpsim::app
