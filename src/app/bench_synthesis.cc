// `rbpsim bench` section "synthesis": what a frame of the robustness and train
// suites costs end to end — sampling, occluder search, the main render, the
// sensor and detector models, ground truth, writing BOP and NOCS — in CPU
// time, each stage and the whole as a multiple of a bare ray cast of the same
// frame (the same scene with its occluder, the rtcIntersect packet loop over
// the image that writes nothing). Then the render job itself on --threads
// workers: the frame-level parallel pipeline as `rbpsim render` runs it.

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "app/bench.h"
#include "core/cpu_time.h"
#include "core/log.h"
#include "dataset/bop_writer.h"
#include "dataset/nocs_writer.h"
#include "dataset/render_job.h"
#include "renderer/raycaster.h"
#include "scene/synthesis.h"

namespace rbpsim::app {
namespace {

namespace fs = std::filesystem;

// A scratch folder removed when the section ends (written files are part of
// what is measured; their content is not kept).
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : path_(fs::temp_directory_path() / fmt::format("rbpsim_bench_{}_{}", name, getpid())) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

struct FrameCosts {
  scene::SynthesisProfile synth;
  double extract_ms = 0;  ///< ExtractSamples: what the training source and eval add
  double bop_ms = 0;
  double nocs_ms = 0;
  double bare_ms = 0;
  int frames = 0;
  int occluded = 0;
  int objects = 0;
};

// CPU ms of a bare ray cast of frame `obs`: its scene rebuilt in a fresh
// ray-caster (the occluder included), one untimed warm-up cast, mean of 3.
double BareCastMs(const scene::FrameSynthesizer& synth, const scene::Observation& obs) {
  renderer::Raycaster raycaster;
  renderer::RenderScene scene = synth.PlaceScene(obs.scene, &raycaster);
  if (obs.occluder) scene.supports.push_back(obs.occluder->primitive);
  raycaster.TraceBare(scene, obs.camera);
  constexpr int kCasts = 3;
  const double start = ProcessCpuMs();
  for (int i = 0; i < kCasts; ++i) raycaster.TraceBare(scene, obs.camera);
  return (ProcessCpuMs() - start) / kCasts;
}

// Frames spread evenly over the suite (every cell's noise, occluder and mask
// settings), one thread so that process CPU time is the frame's cost.
FrameCosts MeasureFrames(const scene::Suite& suite, int frames, const fs::path& scratch) {
  ThreadLimit limit(1);
  const scene::FrameSynthesizer synth(suite);
  const dataset::BopWriter bop(scratch / "bop", suite.camera);
  const dataset::NocsWriter nocs(scratch / "nocs");
  const int64_t total = suite.NumFrames();
  const int n = static_cast<int>(std::min<int64_t>(frames, total));
  FrameCosts c;
  for (int i = -1; i < n; ++i) {  // i = -1: warm-up (tables, first allocations), not counted
    const int k = static_cast<int>(std::max(0, i) * (total / n));
    scene::SynthesisProfile profile;
    const scene::Observation obs = synth.Synthesize(k, &profile);
    double t = ProcessCpuMs();
    const std::vector<ObjectSample> samples = scene::ExtractSamples(obs);
    const double extract = ProcessCpuMs() - t;
    dataset::FramePngs pngs(obs);  // shared as the render job shares it
    t = ProcessCpuMs();
    bop.WriteFrame(obs, k / suite.frames, k % suite.frames, &pngs);
    const double bop_ms = ProcessCpuMs() - t;
    t = ProcessCpuMs();
    nocs.WriteFrame(obs, k / suite.frames, k % suite.frames, &pngs);
    const double nocs_ms = ProcessCpuMs() - t;
    const double bare = BareCastMs(synth, obs);
    if (i < 0) continue;
    scene::SynthesisProfile& s = c.synth;
    s.sample_ms += profile.sample_ms;
    s.place_ms += profile.place_ms;
    s.occluder_ms += profile.occluder_ms;
    s.render_ms += profile.render_ms;
    s.sensor_ms += profile.sensor_ms;
    s.sensor_stage_ms.resize(profile.sensor_stage_ms.size(), 0.0);
    for (size_t j = 0; j < profile.sensor_stage_ms.size(); ++j)
      s.sensor_stage_ms[j] += profile.sensor_stage_ms[j];
    s.detector_ms += profile.detector_ms;
    s.truth_ms += profile.truth_ms;
    c.extract_ms += extract;
    c.bop_ms += bop_ms;
    c.nocs_ms += nocs_ms;
    c.bare_ms += bare;
    c.occluded += obs.occluder.has_value();
    c.objects += static_cast<int>(obs.objects.size());
    ++c.frames;
  }
  return c;
}

void SuiteRows(const std::string& name, const scene::Suite& suite, const BenchContext& context,
               BenchTable* table) {
  const ScratchDir scratch(name);
  const FrameCosts c = MeasureFrames(suite, std::clamp(context.repeats / 2, 2, 16), scratch.path());
  const double n = c.frames;
  const double bare = c.bare_ms / n;
  const std::string section = "synthesis";
  table->Add(section, name + ": bare ray cast", 1, bare, "cpu-ms",
             fmt::format("per frame, mean of {} frames ({} with an occluder, {:.1f} objects)",
                         c.frames, c.occluded, c.objects / n));
  auto row = [&](const std::string& stage, double total_ms, const std::string& what) {
    const double ms = total_ms / n;
    table->Add(section, name + ": " + stage, 1, ms, "cpu-ms",
               fmt::format("{:.2f} x bare; {}", ms / bare, what));
  };
  const scene::SynthesisProfile& s = c.synth;
  row("sampling", s.sample_ms, "cell, shapes, deformation, poses");
  row("scene build", s.place_ms, "ray-caster device, mesh BVHs");
  row("occluder search", s.occluder_ms, "its renders");
  row("main render", s.render_ms, "all outputs, amodal masks, stats");
  row("sensor model", s.sensor_ms, suite.sensor.model.Describe());
  for (size_t j = 0; j < s.sensor_stage_ms.size(); ++j) {
    row("  sensor: " + suite.sensor.model.stage(j).Name(), s.sensor_stage_ms[j],
        "stage of the above");
  }
  row("detector model", s.detector_ms, "segmentation errors");
  row("ground truth", s.truth_ms, "per-object truth");
  row("extract samples", c.extract_ms, "points + NOCS of detected objects");
  row("write BOP", c.bop_ms, "PNGs, PLY models, JSON");
  row("write NOCS", c.nocs_ms, "PNGs, meta, JSON (depth and detector masks: BOP's)");
  const double pipeline = s.Total() + c.bop_ms + c.nocs_ms;
  table->Add(section, name + ": pipeline (synthesis + BOP + NOCS)", 1, pipeline / n, "cpu-ms",
             fmt::format("{:.2f} x bare (target <= 2)", pipeline / c.bare_ms));

  // The render job as `rbpsim render` runs it, frames in parallel.
  ThreadLimit limit(context.threads);
  dataset::RenderJobOptions job;
  job.out = scratch.path() / "job";
  job.bop = true;
  job.nocs = true;
  job.shard.count = std::max(1, suite.NumFrames() / std::max(4, context.repeats));
  if (job.shard.count > 1) job.max_frames = job.shard.count * std::max(4, context.repeats);
  const double cpu = ProcessCpuMs();
  const dataset::RenderJobResult r = dataset::RunRenderJob(suite, job);
  const double cpu_per_frame = (ProcessCpuMs() - cpu) / std::max(1, r.rendered);
  table->Add(section, name + ": render job, bop+nocs", limit.threads(), r.rendered / r.seconds,
             "frames/s",
             fmt::format("{} frames; {:.1f} cpu-ms/frame = {:.2f} x bare; {:.0f}% of {} cores busy",
                         r.rendered, cpu_per_frame, cpu_per_frame / bare,
                         100.0 * (cpu_per_frame * r.rendered / 1e3) / (r.seconds * limit.threads()),
                         limit.threads()));
}

void SynthesisSection(const BenchContext& context, BenchTable* table) {
  for (const char* name : {"robustness", "train"}) {
    SuiteRows(name, scene::LoadSuite(fmt::format("scenes/{}.yaml", name)), context, table);
  }
}

}  // namespace

void AddSynthesisBench(BenchSections* sections) {
  sections->push_back({"synthesis",
                       "pipeline CPU per frame by stage vs a bare ray cast of the same frame "
                       "(robustness, train suites), render job frames/s",
                       SynthesisSection});
}

}  // namespace rbpsim::app
