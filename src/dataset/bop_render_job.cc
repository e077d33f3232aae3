#include "dataset/bop_render_job.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "dataset/bop_writer.h"
#include "dataset/nocs_writer.h"
#include "scene/synthesis.h"

namespace rbpsim::dataset {

using nlohmann::json;

void RenderJobOptions::Check() const {
  if (out.empty()) ThrowInputError("render: --out is required");
  if (!bop && !nocs) ThrowInputError("render: choose at least one format (bop, nocs)");
  if (exr && !nocs)
    ThrowInputError("render: exr files go beside the NOCS layout; add nocs to --format");
  if (max_frames < 0) ThrowInputError("render: --frames must be >= 0 (got {})", max_frames);
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    ThrowInputError("render: bad shard {}/{} (expected I/N with 1 <= I <= N)", shard_index + 1,
                    shard_count);
  if (png_level < 0 || png_level > 9)
    ThrowInputError("render: --png-level must lie in [0, 9] (got {})", png_level);
}

namespace {

// What the folder holds; identical for every shard and rerun of one render.
json Manifest(const scene::Suite& suite, const RenderJobOptions& o, int frames) {
  return {{"suite", suite.name},
          {"seed", suite.seed},
          {"frames", frames},
          {"frames_per_cell", suite.frames},
          {"cells", suite.NumCells()},
          {"camera", suite.camera.ToString()},
          {"sensor", suite.sensor.model.Describe()},
          {"formats", {{"bop", o.bop}, {"nocs", o.nocs}, {"exr", o.exr}}},
          {"png_level", o.png_level},
          {"bop_models", o.bop_models}};
}

}  // namespace

RenderJobResult RunRenderJob(const scene::Suite& suite, const RenderJobOptions& options,
                             const std::function<void(const RenderJobProgress&)>& progress) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  RenderJobResult result;
  const int total =
      options.max_frames > 0 ? std::min(options.max_frames, suite.NumFrames()) : suite.NumFrames();
  result.suite_frames = total;

  const fs::path manifest_path = options.out / "rbpsim_render.json";
  std::error_code ec;
  if (fs::exists(options.out, ec) && !fs::exists(manifest_path, ec) &&
      !(fs::is_directory(options.out, ec) && fs::is_empty(options.out, ec)))
    ThrowInputError(
        "{}: exists and is not an rbpsim render folder (no rbpsim_render.json); "
        "refusing to write into it",
        options.out.string());
  fs::create_directories(options.out);
  const json manifest = Manifest(suite, options, total);
  if (fs::exists(manifest_path)) {
    json existing;
    try {
      existing = json::parse(ReadFile(manifest_path));
    } catch (const json::exception&) {
    }
    if (existing != manifest)
      ThrowInputError("{}: the folder holds another render ({}); use a new --out or delete it",
                      options.out.string(),
                      existing.is_object() ? existing.dump() : "unreadable manifest");
  } else {
    WriteFileAtomic(manifest_path, manifest.dump(2));
  }

  BopWriterOptions bop_options;
  bop_options.png_level = options.png_level;
  bop_options.write_models = options.bop_models;
  const BopWriter bop(options.out / "bop", suite.camera, bop_options);
  NocsWriterOptions nocs_options;
  nocs_options.png_level = options.png_level;
  nocs_options.write_exr = options.exr;
  const NocsWriter nocs(options.out / "nocs", nocs_options);
  if (options.bop) bop.WriteCamera();

  std::vector<int> mine;
  for (int k = options.shard_index; k < total; k += options.shard_count) mine.push_back(k);
  result.shard_frames = static_cast<int>(mine.size());

  const scene::FrameSynthesizer synth(suite);
  std::atomic<int> done{0}, skipped{0}, targeted{0}, in_range{0};
  std::mutex progress_mutex;
  auto is_done = [&](int k) {
    const int cell = k / suite.frames, im = k % suite.frames;
    return (!options.bop || bop.FrameDone(cell, im)) && (!options.nocs || nocs.FrameDone(cell, im));
  };
  tbb::parallel_for(size_t{0}, mine.size(), [&](size_t i) {
    const int k = mine[i];
    const int cell = k / suite.frames, im = k % suite.frames;
    if (is_done(k)) {
      ++skipped;
    } else {
      const scene::Observation obs = synth.Synthesize(k);
      if (options.bop && !bop.FrameDone(cell, im)) bop.WriteFrame(obs, cell, im);
      if (options.nocs && !nocs.FrameDone(cell, im)) nocs.WriteFrame(obs, cell, im);
      if (obs.occluder) {
        ++targeted;
        in_range += obs.occluder->in_range;
      }
    }
    const int d = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress({d, result.shard_frames, skipped.load()});
    }
  });
  result.skipped = skipped;
  result.rendered = result.shard_frames - result.skipped;
  result.occluders_targeted = targeted;
  result.occluders_in_range = in_range;

  if (options.bop) {
    std::vector<std::pair<int, int>> scenes;
    for (int cell = 0; cell * suite.frames < total; ++cell) {
      const int frames = std::min(suite.frames, total - cell * suite.frames);
      scenes.emplace_back(cell, frames);
      result.scenes_finalized += bop.FinalizeScene(cell, frames);
    }
    bop.FinalizeModels(scenes);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace rbpsim::dataset
