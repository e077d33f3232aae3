#pragma once
// Renders a scene suite into datasets on disk: BOP and/or NOCS layout (+ EXR),
// sharded, multi-threaded and resumable; what `rbpsim render` runs.
//
// Frame k of the suite goes to shard (k mod shard_count); BOP scene / NOCS
// folder = sweep cell k / frames, image = k mod frames. Frames are written
// atomically (bop_writer.h, nocs_writer.h), so a rerun skips finished frames,
// and frame k is byte-identical whatever the shard or thread count. The
// scene-level BOP files are merged once every frame of a scene exists, by
// whichever shard completes it. ROOT/rbpsim_render.json records what the
// folder holds; a different suite or seed in the same folder is refused.
//
// The manifest's "shards_done" says which shards have finished, so that a
// merge or a rerun of failed array tasks can check it:
//   "shards_done": {"I/N": {"frames", "rendered", "seconds", "finished_utc", "host"}}
// A shard adds itself once all its frames are on disk; shards finishing at the
// same time serialize on a lock file (ROOT/rbpsim_render.lock, flock), and the
// manifest is replaced atomically, so no entry is lost. Shard I/N counts as
// done when a done shard J/M covers its frames (M divides N, I-1 = J-1 mod M):
// a 1/1 rerun completes every split.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/shard.h"
#include "scene/suite.h"

namespace rbpsim::dataset {

struct RenderJobOptions {
  std::filesystem::path out;
  bool bop = true;
  bool nocs = false;
  bool exr = false;    ///< float EXR depth + NOCS beside the NOCS layout (implies nothing for BOP)
  int max_frames = 0;  ///< render frames [0, max_frames) of the suite; 0 = all
  Shard shard;
  int png_level = 1;       ///< zlib level of every PNG
  bool bop_models = true;  ///< models/obj_*.ply per instance
  void Check() const;
};

struct RenderJobProgress {
  int done = 0;     ///< frames of this shard finished (rendered or skipped)
  int total = 0;    ///< frames of this shard
  int skipped = 0;  ///< finished by an earlier run
};

struct RenderJobResult {
  int suite_frames = 0;  ///< frames in [0, max_frames) over all shards
  int shard_frames = 0;
  int rendered = 0;
  int skipped = 0;
  int occluders_targeted = 0;  ///< frames (rendered here) that got an occluder
  int occluders_in_range = 0;  ///< ... whose target landed in the visib_fract range
  int scenes_finalized = 0;
  double seconds = 0.0;
};

/// Throws InputError for bad options or an output folder holding another render.
RenderJobResult RunRenderJob(const scene::Suite& suite, const RenderJobOptions& options,
                             const std::function<void(const RenderJobProgress&)>& progress = {});

/// The shards of a split into `count` that the manifest in `out` does not list
/// as done (directly or through a coarser split), ascending. Throws InputError
/// when `out` holds no readable manifest of a render of `suite` with `options`'
/// formats (the shard in `options` is ignored).
std::vector<Shard> MissingShards(const scene::Suite& suite, const RenderJobOptions& options,
                                 int count);

}  // namespace rbpsim::dataset
