// `rbpsim bench`: the project's performance figures in one table.
//
// Each module contributes one section: a function that measures and appends
// rows to the table. To add one, write `void XSection(const BenchContext&,
// BenchTable*)` below (guarded by the module's RBPSIM_HAVE_X definition from
// src/app/CMakeLists.txt) and list it in Sections(). `--only a,b` runs a subset.

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.h"
#include "core/error.h"
#include "core/log.h"

#ifdef RBPSIM_HAVE_RENDERER
#include "renderer/benchmark_scene.h"
#endif
#ifdef RBPSIM_HAVE_POSE
#include "pose/rbp_pose.h"
#endif
#ifdef RBPSIM_HAVE_TRAIN
#include "app/train_source.h"
#endif
#if defined(RBPSIM_HAVE_RENDERER) && defined(RBPSIM_HAVE_SHAPES)
#include "core/category.h"
#include "core/rng.h"
#include "shapes/generate.h"
#endif
#ifdef RBPSIM_HAVE_SHAPES
#include "core/category.h"
#include "core/rng.h"
#include "shapes/generate.h"
#include "shapes/gltf_io.h"
#endif

namespace rbpsim::app {
namespace {

struct BenchContext {
  int threads = 2;   ///< the --threads of the run (sections may add a 1-thread row)
  int repeats = 30;  ///< timed repetitions per figure (medians are reported)
};

/// Rows of (section, figure, threads, value, unit, note), printed as one table.
class BenchTable {
 public:
  void Add(const std::string& section, const std::string& figure, int threads, double value,
           const std::string& unit, const std::string& note = "") {
    rows_.push_back({section, figure, threads, value, unit, note});
  }
  void Print() const {
    size_t wf = 6;
    for (const Row& r : rows_) wf = std::max(wf, r.figure.size());
    fmt::print("{:<10} {:<{}} {:>7} {:>11} {:<9} {}\n", "section", "figure", wf, "threads",
               "value", "unit", "note");
    fmt::print("{}\n", std::string(10 + wf + 7 + 11 + 9 + 8 + 10, '-'));
    for (const Row& r : rows_) {
      fmt::print("{:<10} {:<{}} {:>7} {:>11.3f} {:<9} {}\n", r.section, r.figure, wf,
                 r.threads > 0 ? std::to_string(r.threads) : "-", r.value, r.unit, r.note);
    }
  }

 private:
  struct Row {
    std::string section, figure;
    int threads;
    double value;
    std::string unit, note;
  };
  std::vector<Row> rows_;
};

struct BenchSection {
  std::string name;
  std::string what;
  std::function<void(const BenchContext&, BenchTable*)> run;
};

#ifdef RBPSIM_HAVE_RENDERER
// The issue-3 frame: 6 objects on a table at 640x480. With the shapes module
// they are the 6 category generators' instances (~10k triangles each, part
// labels on); without it, procedural bumpy spheres and cylinders.
renderer::BenchmarkScene MakeRendererBenchScene(renderer::Raycaster* raycaster) {
#ifdef RBPSIM_HAVE_SHAPES
  std::vector<renderer::MeshId> meshes;
  std::vector<double> scales;
  for (Category c : kAllCategories) {
    Rng rng = Rng::Derive(2022, {static_cast<uint64_t>(CategoryId(c))});
    const shapes::ShapeInstance shape = shapes::Generate(c, shapes::Family::kTrain, rng);
    const std::vector<uint16_t> parts(shape.face_part.begin(), shape.face_part.end());
    meshes.push_back(raycaster->AddMesh(shape.mesh, parts));
    scales.push_back(shape.scale);
  }
  return renderer::MakeTableScene(raycaster, meshes, scales);
#else
  return renderer::MakeBenchmarkScene(raycaster);
#endif
}

// Bare Embree packet loop vs depth only vs all outputs, same scene, same run.
void RendererSection(const BenchContext& context, BenchTable* table) {
  std::vector<int> thread_counts = {1};
  if (context.threads != 1) thread_counts.push_back(context.threads);
  renderer::RaycasterBenchmarkOptions options;
  options.repeats = context.repeats;
  for (int threads : thread_counts) {
    ThreadLimit limit(threads);
    const int n = limit.threads();
    const renderer::RaycasterBenchmarkResult r =
        renderer::RunRaycasterBenchmark(options, MakeRendererBenchScene);
    const std::string scene =
        fmt::format("{}x{} rays, {} tris, hit {:.1f}%, packets {}", 640, 480, r.triangles,
                    100.0 * r.hit_rate, r.packet_width);
    auto rows = [&](const std::string& figure, const renderer::Timing& t, const std::string& note) {
      table->Add("renderer", figure, n, t.wall_ms, "ms/frame", note);
      table->Add("renderer", figure, n, r.Mrays(t.wall_ms), "Mrays/s",
                 fmt::format("{:.1f} Mrays/s per thread; {:.1f} per core-s of CPU ({:.2f} cpu-ms)",
                             r.Mrays(t.wall_ms) / n, r.Mrays(t.cpu_ms), t.cpu_ms));
    };
    rows("bare rtcIntersect loop", r.bare, scene);
    rows("depth only", r.depth,
         fmt::format("{:.2f} x bare throughput (cpu {:.2f} x); frame digest {:016x}",
                     r.bare.wall_ms / r.depth.wall_ms, r.bare.cpu_ms / r.depth.cpu_ms,
                     r.depth_digest));
    rows("all outputs", r.all,
         fmt::format("{:.2f} x bare throughput (cpu {:.2f} x); amodal boxes {} px; frame digest {:016x}",
                     r.bare.wall_ms / r.all.wall_ms, r.bare.cpu_ms / r.all.cpu_ms,
                     r.amodal_box_pixels, r.all_digest));
    table->Add("renderer", "mesh vertex update", n, r.rebuild.wall_ms, "ms",
               fmt::format("rebuild BVH of {} tris ({:.2f} cpu-ms)", r.rebuild_triangles,
                           r.rebuild.cpu_ms));
  }
}
#endif

#ifdef RBPSIM_HAVE_SHAPES
// Generation time per instance (train family, default ~10k triangles) for
// each category, and the .glb encoding time, on one thread (the generators
// are serial; `rbpsim shapes` runs them one after another). Medians over
// `repeats` instances, each from its own seed.
void ShapesSection(const BenchContext& context, BenchTable* table) {
  using Clock = std::chrono::steady_clock;
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const shapes::GeneratorOptions options;  // the default triangle target
  std::vector<double> encode_ms;
  size_t encode_bytes = 0;
  for (Category c : kAllCategories) {
    std::vector<double> generate_ms;
    size_t triangles = 0;
    for (int r = 0; r < context.repeats; ++r) {
      Rng rng = Rng::Derive(2022, {static_cast<uint64_t>(CategoryId(c)), static_cast<uint64_t>(r)});
      const auto t0 = Clock::now();
      const shapes::ShapeInstance inst = shapes::Generate(c, shapes::Family::kTrain, rng, options);
      const auto t1 = Clock::now();
      const std::string glb = shapes::EncodeGlb(inst);
      const auto t2 = Clock::now();
      generate_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      encode_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
      triangles = inst.mesh.NumFaces();
      encode_bytes = std::max(encode_bytes, glb.size());
    }
    table->Add("shapes", fmt::format("generate {}", CategoryName(c)), 1, median(generate_ms),
               "ms/inst",
               fmt::format("{} triangles (target {})", triangles, options.target_triangles));
  }
  table->Add("shapes", ".glb encode", 1, median(encode_ms), "ms/inst",
             fmt::format("median over all categories, up to {} kB", encode_bytes / 1024));
}
#endif

#ifdef RBPSIM_HAVE_POSE
// Issue 6: RBP-Pose inference latency per object (fast path, random weights,
// strided pooling) at batch 1 and 8 for both presets, with each stage's share,
// and the cost of one cpu-preset training step at batch 32 (reference modules).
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
  for (bool face : {false, true}) {
    table->Add("pose", fmt::format("cpu train step B=32{}", face ? " + face branch" : ""),
               context.threads, pose::MeasureTrainStepMs(cpu, 32, face, 2), "ms",
               "forward + backward + Adam, best of 2");
  }
}
#endif

#ifdef RBPSIM_HAVE_TRAIN
// Issue 7: one trainer step (forward + backward + Ranger, every loss of the
// stage) at batch 32 with the cpu preset, and the scene source's data rate on
// scenes/train.yaml; the source keeps up when samples/s >= 32 / step time.
void TrainSection(const BenchContext& context, BenchTable* table) {
  const int steps = std::max(2, std::min(context.repeats, 5));
  for (int stage : {1, 2}) {
    const TrainBenchResult r =
        MeasureTraining("scenes/train.yaml", stage, 32, steps, context.threads);
    table->Add("train", fmt::format("stage {} step B=32 cpu preset", stage), r.threads, r.step_s, "s",
               fmt::format("median of {} (min {:.3f}); forward + backward + Ranger", steps, r.step_s_min));
    if (stage == 1) {
      table->Add("train", "scene source (train.yaml)", r.threads, r.samples_per_s, "samples/s",
                 fmt::format("{:.2f} frames/s; keeps up if >= {:.1f}", r.frames_per_s, 32 / r.step_s));
    }
  }
}
#endif

std::vector<BenchSection> Sections() {
  std::vector<BenchSection> sections;
#ifdef RBPSIM_HAVE_RENDERER
  sections.push_back({"renderer", "Embree frame: bare loop, depth only, all outputs",
                      RendererSection});
#endif
#ifdef RBPSIM_HAVE_SHAPES
  sections.push_back(
      {"shapes", "category generators (ms per instance) and .glb encoding", ShapesSection});
#endif
#ifdef RBPSIM_HAVE_TRAIN
  sections.push_back({"train", "trainer step at batch 32 (cpu preset) and scene data rate", TrainSection});
#endif
#ifdef RBPSIM_HAVE_POSE
  sections.push_back({"pose", "RBP-Pose latency per object (both presets) and cpu training step", PoseSection});
#endif
  return sections;
}

std::vector<std::string> SplitComma(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

struct BenchOptions {
  std::string only;  ///< comma list of section names; empty = all
  int repeats = 30;
  bool list = false;
};

void RunBench(const BenchOptions& options) {
  if (options.repeats < 1) ThrowInputError("bench: --repeats must be >= 1 (got {})", options.repeats);
  const std::vector<BenchSection> sections = Sections();
  if (options.list) {
    for (const BenchSection& s : sections) fmt::print("{:<10} {}\n", s.name, s.what);
    return;
  }
  const std::vector<std::string> only = SplitComma(options.only);
  for (const std::string& name : only) {
    const bool known = std::any_of(sections.begin(), sections.end(),
                                   [&](const BenchSection& s) { return s.name == name; });
    if (!known) {
      std::string names;
      for (const BenchSection& s : sections) names += (names.empty() ? "" : ", ") + s.name;
      ThrowInputError("bench: unknown section \"{}\" in --only (this build has: {})", name,
                      names.empty() ? "none" : names);
    }
  }
  BenchContext context;
  context.threads = Globals().threads;
  context.repeats = options.repeats;
  BenchTable table;
  for (const BenchSection& s : sections) {
    if (!only.empty() && std::find(only.begin(), only.end(), s.name) == only.end()) continue;
    spdlog::info("bench: {} ({})", s.name, s.what);
    s.run(context, &table);
  }
  table.Print();
}

}  // namespace

void AddBenchCommand(CLI::App& app) {
  auto options = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand("bench", "Measure the performance figures, print one table");
  cmd->add_option("--only", options->only, "Comma list of sections to run (default: all)");
  cmd->add_option("--repeats", options->repeats, "Timed repetitions per figure (median)")
      ->capture_default_str();
  cmd->add_flag("--list", options->list, "List the sections this build has");
  cmd->callback([options] { RunBench(*options); });
}

}  // namespace rbpsim::app
