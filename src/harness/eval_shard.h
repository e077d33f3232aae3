#pragma once
// Sharded evaluation: `rbpsim eval --shard I/N` evaluates the frames k with
// k mod N = I-1 (core/shard.h, the split `rbpsim render --shard` uses) and
// writes an eval folder of those records plus shard.json; `rbpsim merge`
// combines the N folders into the folder the unsharded run writes.
//
// shard.json, schema "rbpsim.eval_shard" version 1:
//   {"schema", "schema_version", "shard": "I/N", "shard_index" (0-based),
//    "shard_count", "frames_total", "frames" (this shard's), "records",
//    "run": identity}
// where identity is what every shard of one run must share: the suite (name,
// seed and a digest of its YAML) or the dataset, the estimator (kind, the
// options it reads, a digest of its model file; for exec: the command, its
// timeout and a digest of each file the command names), the mask source and the rbpsim build
// (BuildCommit()). Merging refuses folders whose identities, frame sets or
// shard counts differ, and a missing or doubled shard, naming the folder.
//
// The merged records are the shards' records in frame order (each frame's
// records come whole from the one shard that owns it, in their file order),
// so records.jsonl and records.csv are byte-identical to the unsharded run's
// but for each object's measured latency_ms, and every metric equal; only
// metrics.json's "timing" differs (the shards' stage times summed, plus
// "shards"). Shards render no example frames (eval --examples), so the merged
// report has none.

#include <nlohmann/json.hpp>
#include <vector>

#include "core/fs.h"
#include "core/shard.h"
#include "eval/summary.h"
#include "harness/estimators.h"
#include "harness/eval_loop.h"

namespace rbpsim::harness {

inline constexpr int kShardSchemaVersion = 1;

/// The identity of a suite run: suite name, seed, FNV-1a digest of the YAML
/// file, estimator and loop options, build commit.
nlohmann::json SuiteRunIdentity(const fs::path& suite_yaml, const scene::Suite& suite,
                                const EstimatorOptions& estimator, const LoopOptions& loop);

/// The identity of a dataset run: the dataset's name, layout and split, the
/// estimator and loop options, build commit.
nlohmann::json DatasetRunIdentity(const DatasetLayout& layout, const EstimatorOptions& estimator,
                                  const LoopOptions& loop);

/// Writes the eval folder of one shard's run (run.shard, run.frames_total as
/// the loop set them) with shard.json beside the report files, atomically.
eval::Summary WriteEvalShard(const fs::path& out, EvalRun run, const nlohmann::json& identity);

/// What a merge combined.
struct MergeResult {
  int shards = 0;
  int frames = 0;
  size_t records = 0;
  eval::Summary summary;
};

/// Merges shard folders into the eval folder `out` (replaced atomically; it
/// may not be one of the shards). Throws InputError naming the folder when a
/// folder is no eval shard, belongs to another run (suite, seed, estimator,
/// frame set, shard count, build), is given twice, holds records of frames
/// it does not own, or when a shard is missing.
MergeResult MergeEvalShards(const fs::path& out, const std::vector<fs::path>& shard_dirs);

}  // namespace rbpsim::harness
