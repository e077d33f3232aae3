// `rbpsim render`: render a scene suite into BOP and/or NOCS-layout datasets
// (+ EXR), sharded, multi-threaded and resumable (dataset/render_job.h).

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/progress.h"
#include "core/error.h"
#include "core/log.h"
#include "dataset/render_job.h"
#include "scene/suite.h"

namespace rbpsim::app {
namespace {

struct RenderOptions {
  std::string scene;
  std::string out;
  std::string formats = "bop,nocs";
  int frames = 0;
  int64_t seed = -1;  ///< -1 = the suite's seed
  std::string shard = "1/1";
  int png_level = 1;
  bool no_models = false;
  int missing_shards = 0;  ///< > 0: print the shards of this split not yet done, render nothing
};

void ParseFormats(const std::string& text, dataset::RenderJobOptions* job) {
  job->bop = job->nocs = job->exr = false;
  std::stringstream ss(text);
  for (std::string f; std::getline(ss, f, ',');) {
    if (f == "bop") {
      job->bop = true;
    } else if (f == "nocs") {
      job->nocs = true;
    } else if (f == "exr") {
      job->exr = true;
    } else {
      ThrowInputError("--format: unknown format \"{}\" (expected a comma list of bop, nocs, exr)",
                      f);
    }
  }
  if (job->exr && !job->nocs) job->nocs = true;  // EXR files sit beside the NOCS layout
}

void RunRender(const RenderOptions& o) {
  ThreadLimit limit(Globals().threads);
  scene::Suite suite = scene::LoadSuite(o.scene);
  if (o.seed >= 0) suite.seed = static_cast<uint64_t>(o.seed);
  dataset::RenderJobOptions job;
  job.out = o.out;
  ParseFormats(o.formats, &job);
  job.shard = ParseShardFlag(o.shard);
  job.max_frames = o.frames;
  job.png_level = o.png_level;
  job.bop_models = !o.no_models;
  if (o.missing_shards > 0) {
    // A Slurm array spec ("1,4,7"): `sbatch --array=$(rbpsim render ... --missing-shards N)`.
    std::vector<std::string> indices;
    for (const Shard& s : dataset::MissingShards(suite, job, o.missing_shards))
      indices.push_back(std::to_string(s.index + 1));
    fmt::print("{}\n", fmt::join(indices, ","));
    return;
  }
  spdlog::info("render: suite {} ({} cells x {} frames, seed {}), shard {}, {} threads -> {}",
               suite.name, suite.NumCells(), suite.frames, suite.seed, o.shard, limit.threads(),
               o.out);
  Progress progress("render", "frames");
  const dataset::RenderJobResult r = dataset::RunRenderJob(
      suite, job,
      [&](const dataset::RenderJobProgress& p) { progress.Update(p.done, p.total, p.skipped); });
  const double fps = r.seconds > 0 ? r.rendered / r.seconds : 0.0;
  fmt::print("rendered {} frames ({} already done) of {} in {:.2f} s: {:.1f} frames/s", r.rendered,
             r.skipped, r.shard_frames, r.seconds, fps);
  if (r.occluders_targeted > 0)
    fmt::print("; occluded targets in range {}/{}", r.occluders_in_range, r.occluders_targeted);
  fmt::print("\n");
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto options = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render a scene suite to a dataset (BOP, NOCS layout, EXR), sharded, resumable");
  cmd->add_option("--scene", options->scene, "Scene suite YAML (scenes/*.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", options->out, "Output folder (bop/, nocs/ inside); rerun to resume")
      ->required();
  cmd->add_option("--format", options->formats, "Comma list of bop, nocs, exr")
      ->capture_default_str();
  cmd->add_option("--frames", options->frames, "Render only frames [0, N) of the suite (0 = all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", options->seed, "Override the suite's seed")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--shard", options->shard, "Render shard I of N (frames k with k mod N = I-1)")
      ->capture_default_str();
  cmd->add_option("--png-level", options->png_level, "zlib level of the PNGs (0-9)")
      ->capture_default_str()
      ->check(CLI::Range(0, 9));
  cmd->add_flag("--no-models", options->no_models, "Skip the BOP models/obj_*.ply files");
  cmd->add_option("--missing-shards", options->missing_shards,
                  "Print the shards I of a split into N that the manifest does not list as done "
                  "(comma list, empty when complete) and render nothing")
      ->check(CLI::PositiveNumber);
  cmd->callback([options] { RunRender(*options); });
}

}  // namespace rbpsim::app
