// `rbpsim merge`: combine the folders of `rbpsim eval --shard I/N` into the
// eval folder the unsharded run writes (harness/eval_shard.h).

#include <fmt/format.h>

#include <string>
#include <vector>

#include "app/commands.h"
#include "harness/eval_shard.h"

namespace rbpsim::app {
namespace {

struct MergeOptions {
  std::string out;
  std::vector<std::string> shards;
};

void RunMerge(const MergeOptions& o) {
  const std::vector<fs::path> dirs(o.shards.begin(), o.shards.end());
  const harness::MergeResult r = harness::MergeEvalShards(o.out, dirs);
  const eval::Metrics& m = r.summary.mean;
  fmt::print("merged {} shards: {} frames, {} records -> {}\n", r.shards, r.frames, r.records,
             o.out);
  fmt::print("IoU50 {:.1f}  IoU75 {:.1f}  5deg5cm {:.1f}  10deg5cm {:.1f}  ({} failures)\n",
             m.iou50, m.iou75, m.deg5_cm5, m.deg10_cm5, m.num_failures);
}

}  // namespace

void AddMergeCommand(CLI::App& app) {
  auto o = std::make_shared<MergeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "merge", "Combine `eval --shard I/N` folders into the unsharded run's eval folder");
  cmd->add_option("--out", o->out, "Eval folder to write (replaced atomically)")->required();
  cmd->add_option("shards", o->shards, "The shard folders, one per shard 1..N, any order")
      ->required();
  cmd->callback([o] { RunMerge(*o); });
}

}  // namespace rbpsim::app
