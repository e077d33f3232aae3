// `rbpsim bench` section "pose": RBP-Pose inference latency and a training step.

#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <utility>

#include "app/bench.h"
#include "pose/rbp_pose.h"

namespace rbpsim::app {
namespace {

// Issue 6: RBP-Pose inference latency per object (fast path, random weights,
// strided pooling) at batch 1 and 8 for both presets, with each stage's share,
// and the cost of one cpu-preset training step at batch 32 (fused and reference 3D-GCN).
void PoseSection(const BenchContext& context, BenchTable* table) {
  const int repeats = std::min(context.repeats, 10);
  for (const char* preset : {"paper", "cpu"}) {
    for (int batch : {1, 8}) {
      pose::RunnerOptions options;
      options.config = pose::NetConfig::FromPreset(preset);
      options.threads = context.threads;
      const pose::LatencyResult r = pose::MeasureLatency(options, batch, repeats);
      std::string shares;
      for (const auto& [stage, share] : r.stage_share) {
        shares += fmt::format("{}{} {:.0f}%", shares.empty() ? "" : "; ", stage, 100 * share);
      }
      table->Add("pose", fmt::format("{} inference, batch {}", preset, batch), context.threads,
                 r.ms_per_object, "ms/object", shares);
    }
  }
  const pose::NetConfig cpu = pose::NetConfig::Cpu();
  for (auto [face, reference] : {std::pair{false, false}, {true, false}, {false, true}}) {
    table->Add("pose",
               fmt::format("cpu train step B=32{}{}", face ? " + face branch" : "",
                           reference ? " (reference 3D-GCN)" : ""),
               context.threads, pose::MeasureTrainStepMs(cpu, 32, face, 2, reference), "ms",
               "forward + backward + Adam, best of 2");
  }
}

}  // namespace

void AddPoseBench(BenchSections* sections) {
  sections->push_back(
      {"pose", "RBP-Pose latency per object (both presets) and cpu training step", PoseSection});
}

}  // namespace rbpsim::app
