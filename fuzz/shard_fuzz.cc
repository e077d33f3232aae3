// Eval shard folders as `rbpsim merge` reads them (harness/eval_shard.h): a/ and
// b/ with shard.json, records.jsonl and metrics.json, as an "@@ path" archive
// (fuzz_files.h), merged into a fresh out/ (which writes the merged report).
#include "core/error.h"
#include "fuzz_files.h"
#include "harness/eval_shard.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rbpsim;
  const fuzz::fs::path root = fuzz::FreshScratch();
  fuzz::WriteArchive(root, fuzz::AsView(data, size));
  try {
    harness::MergeEvalShards(root / "out", {root / "a", root / "b"});
  } catch (const InputError&) {
  }
  return 0;
}
