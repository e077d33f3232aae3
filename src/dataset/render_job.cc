#include "dataset/render_job.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <ctime>
#include <mutex>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "core/parallel.h"
#include "dataset/bop_writer.h"
#include "dataset/nocs_writer.h"
#include "scene/synthesis.h"

namespace rbpsim::dataset {

using nlohmann::json;

void RenderJobOptions::Check() const {
  if (out.empty()) ThrowInputError("render: no output folder given");
  if (!bop && !nocs) ThrowInputError("render: choose at least one format (bop, nocs)");
  if (exr && !nocs)
    ThrowInputError("render: exr files go beside the NOCS layout; add the nocs format");
  if (max_frames < 0) ThrowInputError("render: frame count must be >= 0 (got {})", max_frames);
  shard.Check();
  if (png_level < 0 || png_level > 9)
    ThrowInputError("render: PNG level must lie in [0, 9] (got {})", png_level);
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

constexpr char kShardsDone[] = "shards_done";

// Holds an exclusive flock on ROOT/rbpsim_render.lock while the manifest is
// read and replaced. A file system without locks degrades to unlocked updates
// (shards finishing in the same instant may then drop an entry, never frames).
class ManifestLock {
 public:
  explicit ManifestLock(const fs::path& root) {
    fd_ = ::open((root / "rbpsim_render.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ >= 0 && ::flock(fd_, LOCK_EX) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~ManifestLock() {
    if (fd_ >= 0) ::close(fd_);  // closing releases the lock
  }
  ManifestLock(const ManifestLock&) = delete;
  ManifestLock& operator=(const ManifestLock&) = delete;

 private:
  int fd_ = -1;
};

json ReadManifest(const fs::path& path) {
  try {
    return json::parse(ReadFile(path));
  } catch (const json::exception&) {
    return json();
  }
}

json WithoutStatus(json manifest) {
  if (manifest.is_object()) manifest.erase(kShardsDone);
  return manifest;
}

// Creates the manifest, or checks that the folder holds this render.
void OpenManifest(const fs::path& root, const json& manifest) {
  const fs::path path = root / "rbpsim_render.json";
  const ManifestLock lock(root);
  if (!fs::exists(path)) {
    WriteFileAtomic(path, manifest.dump(2));
    return;
  }
  const json existing = ReadManifest(path);
  if (WithoutStatus(existing) != manifest)
    ThrowInputError(
        "{}: the folder holds another render ({}); render into a new folder or delete it",
        root.string(),
        existing.is_object() ? WithoutStatus(existing).dump() : "unreadable manifest");
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

void MarkShardDone(const fs::path& root, const Shard& shard, const RenderJobResult& r) {
  const fs::path path = root / "rbpsim_render.json";
  const ManifestLock lock(root);
  json manifest = ReadManifest(path);
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  manifest[kShardsDone][shard.ToString()] = {{"frames", r.shard_frames},
                                             {"rendered", r.rendered},
                                             {"seconds", r.seconds},
                                             {"finished_utc", UtcNow()},
                                             {"host", host}};
  WriteFileAtomic(path, manifest.dump(2));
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
  OpenManifest(options.out, Manifest(suite, options, total));

  BopWriterOptions bop_options;
  bop_options.png_level = options.png_level;
  bop_options.write_models = options.bop_models;
  const BopWriter bop(options.out / "bop", suite.camera, bop_options);
  NocsWriterOptions nocs_options;
  nocs_options.png_level = options.png_level;
  nocs_options.write_exr = options.exr;
  const NocsWriter nocs(options.out / "nocs", nocs_options);
  if (options.bop) bop.WriteCamera();

  const std::vector<int> mine = options.shard.Frames(total);
  result.shard_frames = static_cast<int>(mine.size());

  const scene::FrameSynthesizer synth(suite);
  std::atomic<int> done{0}, skipped{0}, targeted{0}, in_range{0};
  std::mutex progress_mutex;
  auto is_done = [&](int k) {
    const int cell = k / suite.frames, im = k % suite.frames;
    return (!options.bop || bop.FrameDone(cell, im)) && (!options.nocs || nocs.FrameDone(cell, im));
  };
  ParallelFor(size_t{0}, mine.size(), [&](size_t i) {
    const int k = mine[i];
    const int cell = k / suite.frames, im = k % suite.frames;
    if (is_done(k)) {
      ++skipped;
    } else {
      const scene::Observation obs = synth.Synthesize(k);
      FramePngs pngs(obs);  // depth and detector masks, encoded once for both layouts
      if (options.bop && !bop.FrameDone(cell, im)) bop.WriteFrame(obs, cell, im, &pngs);
      if (options.nocs && !nocs.FrameDone(cell, im)) nocs.WriteFrame(obs, cell, im, &pngs);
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
  // Every frame of the shard is on disk (each written atomically above).
  MarkShardDone(options.out, options.shard, result);
  return result;
}

std::vector<Shard> MissingShards(const scene::Suite& suite, const RenderJobOptions& options,
                                 int count) {
  options.Check();
  if (count < 1) ThrowInputError("render: shard count must be >= 1 (got {})", count);
  const int total =
      options.max_frames > 0 ? std::min(options.max_frames, suite.NumFrames()) : suite.NumFrames();
  const fs::path path = options.out / "rbpsim_render.json";
  if (!fs::exists(path))
    ThrowInputError("{}: no render manifest (rbpsim_render.json); nothing rendered there yet",
                    options.out.string());
  const json manifest = ReadManifest(path);
  if (WithoutStatus(manifest) != Manifest(suite, options, total))
    ThrowInputError("{}: holds another render ({})", path.string(),
                    manifest.is_object() ? WithoutStatus(manifest).dump() : "unreadable");
  std::vector<Shard> done;
  if (manifest.contains(kShardsDone) && manifest[kShardsDone].is_object())
    for (const auto& [key, entry] : manifest[kShardsDone].items()) {
      try {
        done.push_back(ParseShard(key));
      } catch (const InputError&) {
        ThrowInputError("{}: {}: bad shard key \"{}\"", path.string(), kShardsDone, key);
      }
    }
  std::vector<Shard> missing;
  for (int i = 0; i < count; ++i) {
    bool covered = false;
    for (const Shard& d : done)
      covered = covered || (count % d.count == 0 && i % d.count == d.index);
    if (!covered) missing.push_back({i, count});
  }
  return missing;
}

}  // namespace rbpsim::dataset
