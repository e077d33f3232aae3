#pragma once
// An eval folder: records.jsonl (lossless, what `rbpsim regress` pairs),
// records.csv, metrics.json and index.html, written into a staging folder and
// moved into place at once, so a failed run never leaves a half-written report.

#include <map>
#include <string>

#include "core/fs.h"
#include "eval/summary.h"
#include "harness/eval_loop.h"

namespace rbpsim::harness {

/// Throws InputError when `out` exists and is not an eval folder (it would be
/// replaced); call it before the run so that a long run does not end in it.
void CheckEvalOutput(const fs::path& out);

/// Writes the folder (commit = BuildCommit() unless run.info has one, timing
/// gains "summary_s") and returns the summary of the records. `extra_files`
/// (name -> bytes, e.g. a shard's shard.json) go into the folder with the rest.
eval::Summary WriteEvalFolder(const fs::path& out, EvalRun run,
                              const std::map<std::string, std::string>& extra_files = {});

}  // namespace rbpsim::harness
