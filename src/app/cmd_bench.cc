// `rbpsim bench`: the project's performance figures in one table. The
// sections live in bench_<module>.cc (bench.h says how to add one); this file
// holds the table, the section list and the command.

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "app/bench.h"
#include "app/commands.h"
#include "core/error.h"
#include "core/log.h"

#ifdef RBPSIM_HAVE_RENDERER
#include "renderer/raycaster.h"
#endif

namespace rbpsim::app {

void BenchTable::Add(const std::string& section, const std::string& figure, int threads,
                     double value, const std::string& unit, const std::string& note) {
  rows_.push_back({section, figure, threads, value, unit, note});
}

void BenchTable::Print() const {
  size_t wf = 6;
  for (const Row& r : rows_) wf = std::max(wf, r.figure.size());
  fmt::print("{:<10} {:<{}} {:>7} {:>11} {:<9} {}\n", "section", "figure", wf, "threads", "value",
             "unit", "note");
  fmt::print("{}\n", std::string(10 + wf + 7 + 11 + 9 + 8 + 10, '-'));
  for (const Row& r : rows_) {
    fmt::print("{:<10} {:<{}} {:>7} {:>11.3f} {:<9} {}\n", r.section, r.figure, wf,
               r.threads > 0 ? std::to_string(r.threads) : "-", r.value, r.unit, r.note);
  }
}

namespace {

// One block per module, in the order the table prints them.
BenchSections Sections() {
  BenchSections sections;
#ifdef RBPSIM_HAVE_RENDERER
  AddRendererBench(&sections);
#endif
#ifdef RBPSIM_HAVE_SHAPES
  AddShapesBench(&sections);
#endif
#ifdef RBPSIM_HAVE_SCENE
  AddSynthesisBench(&sections);
#endif
#ifdef RBPSIM_HAVE_TRAIN
  AddTrainBench(&sections);
#endif
#ifdef RBPSIM_HAVE_POSE
  AddPoseBench(&sections);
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
  std::string raycaster;  ///< RBPSIM_RAYCASTER for every ray-caster of the run
};

// --raycaster forces a ray-caster path (packet width, shading, Embree ISA) in
// every Raycaster of the run, as the environment variable does for any command.
void ForceRaycasterPath(const std::string& spec) {
  if (spec.empty()) return;
#ifdef RBPSIM_HAVE_RENDERER
  setenv("RBPSIM_RAYCASTER", spec.c_str(), 1);
  renderer::RaycasterOptions check;
  check.ApplyEnvironment();  // InputError on a malformed value, before any section runs
#else
  ThrowInputError("bench: --raycaster needs the renderer module in the build");
#endif
}

void RunBench(const BenchOptions& options) {
  if (options.repeats < 1)
    ThrowInputError("bench: --repeats must be >= 1 (got {})", options.repeats);
  const BenchSections sections = Sections();
  const std::vector<std::string> only = SplitComma(options.only);
  const auto here = [&](const std::string& name) {
    return std::any_of(sections.begin(), sections.end(),
                       [&](const BenchSection& s) { return s.name == name; });
  };
  // rbpsim has no LibTorch sections (train, pose): the list of all sections,
  // and a run that may include one, are rbpsim-torch's, as one table.
  if (BuildHasLibTorch() && !LinksLibTorch() &&
      (options.list || only.empty() || !std::all_of(only.begin(), only.end(), here)))
    RequireLibTorch("`rbpsim bench` with its train or pose section");
  if (options.list) {
    for (const BenchSection& s : sections) fmt::print("{:<10} {}\n", s.name, s.what);
    return;
  }
  for (const std::string& name : only) {
    if (!here(name)) {
      std::string names;
      for (const BenchSection& s : sections) names += (names.empty() ? "" : ", ") + s.name;
      ThrowInputError("bench: unknown section \"{}\" in --only (this build has: {})", name,
                      names.empty() ? "none" : names);
    }
  }
  ForceRaycasterPath(options.raycaster);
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
  cmd->add_option("--raycaster", options->raycaster,
                  "Force a ray-caster path, as RBPSIM_RAYCASTER: e.g. packet_width=8 (AVX2 "
                  "shading), packet_width=8,avx2=0 (portable), avx512=0 or embree_isa=avx2");
  cmd->add_flag("--list", options->list, "List the sections this build has");
  cmd->callback([options] { RunBench(*options); });
}

}  // namespace rbpsim::app
