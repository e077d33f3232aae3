// End to end: `rbpsim eval --shard I/N` on every shard and `rbpsim merge` give
// the folder the unsharded eval writes (records byte-identical, every metric
// equal); merging shards of other runs, a missing or a doubled shard exits 2
// naming it.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "core/fs.h"
#include "testing/run_rbpsim.h"
#include "testing/temp_dir.h"

namespace rbpsim {
namespace {

using ::rbpsim::testing::RunRbpsim;
using ::rbpsim::testing::RunResult;
using json = nlohmann::json;

const fs::path& Dir() { return ::rbpsim::testing::ScratchDir("rbpsim_eval_shard_test"); }

// The oracle with noise and failures, so that records differ per object and the
// APs are not trivially 100.
const char kEval[] =
    "--threads 2 eval --suite scenes/ci.yaml --estimator oracle --oracle-rot-deg 3 "
    "--oracle-trans-m 0.01 --oracle-fail 0.1 --oracle-seed 7 ";

fs::path Eval(const std::string& name, const std::string& args) {
  const fs::path out = Dir() / name;
  if (fs::exists(out / "metrics.json")) return out;
  const RunResult r = RunRbpsim(kEval + args + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return out;
}

fs::path Shard(int i, int n, const std::string& args = "--frames 6", const std::string& tag = "") {
  return Eval("shard" + tag + std::to_string(i) + "of" + std::to_string(n),
              args + " --shard " + std::to_string(i) + "/" + std::to_string(n));
}

RunResult Merge(const fs::path& out, const std::vector<fs::path>& shards) {
  std::string args = "merge --out " + out.string();
  for (const fs::path& s : shards) args += " " + s.string();
  return RunRbpsim(args);
}

json WithoutTiming(json metrics) {
  metrics["run"].erase("timing");
  return metrics;
}

void ExpectSameEvalFolder(const fs::path& merged, const fs::path& unsharded) {
  EXPECT_EQ(ReadFile(merged / "records.jsonl"), ReadFile(unsharded / "records.jsonl"));
  EXPECT_EQ(ReadFile(merged / "records.csv"), ReadFile(unsharded / "records.csv"));
  const json a = json::parse(ReadFile(merged / "metrics.json"));
  const json b = json::parse(ReadFile(unsharded / "metrics.json"));
  EXPECT_EQ(WithoutTiming(a), WithoutTiming(b));
  EXPECT_TRUE(fs::exists(merged / "index.html"));
  EXPECT_FALSE(fs::exists(merged / "shard.json"));  // exactly what the unsharded run writes
}

TEST(EvalShard, ShardsMergeToTheUnshardedRun) {
  const fs::path whole = Eval("whole", "--frames 6");
  // Shards in any order on the command line.
  const fs::path out = Dir() / "merged3";
  const RunResult r = Merge(out, {Shard(3, 3), Shard(1, 3), Shard(2, 3)});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameEvalFolder(out, whole);
  const json m = json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["run"]["timing"]["shards"], 3);
  EXPECT_EQ(m["run"]["num_frames"], 6);
  // Each shard holds exactly its frames.
  const json s2 = json::parse(ReadFile(Shard(2, 3) / "shard.json"));
  EXPECT_EQ(s2["shard"], "2/3");
  EXPECT_EQ(s2["frames"], 2);  // frames 1, 4
  EXPECT_EQ(s2["frames_total"], 6);
  const json s2_metrics = json::parse(ReadFile(Shard(2, 3) / "metrics.json"));
  EXPECT_EQ(s2_metrics["run"]["num_frames"], 2);
}

TEST(EvalShard, MoreShardsThanFramesAndOneShard) {
  const fs::path whole = Eval("whole3", "--frames 3");
  const fs::path out = Dir() / "merged5";
  const std::string args = "--frames 3";
  const RunResult r = Merge(out, {Shard(1, 5, args), Shard(2, 5, args), Shard(3, 5, args),
                                  Shard(4, 5, args), Shard(5, 5, args)});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameEvalFolder(out, whole);
  const fs::path one = Dir() / "merged1";
  const RunResult r1 = Merge(one, {Shard(1, 1, args)});
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  ExpectSameEvalFolder(one, whole);
}

TEST(EvalShard, MissingOrDoubledShardExitsTwoNamingIt) {
  const fs::path out = Dir() / "refused";
  RunResult r = Merge(out, {Shard(1, 3), Shard(3, 3)});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("shard 2/3 missing"), std::string::npos) << r.output;
  r = Merge(out, {Shard(1, 3), Shard(2, 3), Shard(1, 3), Shard(3, 3)});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("shard 1/3 given twice"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));  // nothing half-written
}

TEST(EvalShard, ShardsOfAnotherRunExitTwoNamingTheDifference) {
  const fs::path out = Dir() / "refused_other";
  struct Case {
    fs::path other;
    const char* what;
  };
  const Case cases[] = {
      {Shard(3, 3, "--frames 6 --seed 5", "seed"), "seed"},
      {Shard(3, 3, "--frames 6 --oracle-size-rel 0.05", "size"), "estimator"},
      {Shard(3, 3, "--frames 6 --gt-masks", "gtmask"), "gt_masks"},
      {Shard(3, 3, "--frames 5", "five"), "another frame set"},
      {Shard(2, 2, "--frames 6"), "another split"},
  };
  for (const Case& c : cases) {
    const RunResult r = Merge(out, {Shard(1, 3), Shard(2, 3), c.other});
    EXPECT_EQ(r.exit_code, 2) << c.what << ": " << r.output;
    EXPECT_NE(r.output.find(c.what), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.other.string()), std::string::npos) << r.output;
  }
  // Another rbpsim build: the shard's recorded commit differs.
  const fs::path other_build = Dir() / "other_build";
  fs::remove_all(other_build);
  fs::copy(Shard(3, 3), other_build);
  json manifest = json::parse(ReadFile(other_build / "shard.json"));
  manifest["run"]["rbpsim_commit"] = "0123456789ab";
  WriteFileAtomic(other_build / "shard.json", manifest.dump());
  RunResult r = Merge(out, {Shard(1, 3), Shard(2, 3), other_build});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("rbpsim_commit"), std::string::npos) << r.output;
  // An unsharded eval folder is no shard; the output may not be a shard.
  r = Merge(out, {Shard(1, 3), Eval("whole", "--frames 6")});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("not an eval shard"), std::string::npos) << r.output;
  r = Merge(Shard(1, 3), {Shard(1, 3), Shard(2, 3), Shard(3, 3)});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("one of the shards"), std::string::npos) << r.output;
  // A shard whose records were tampered with (a frame of another shard).
  const fs::path tampered = Dir() / "tampered";
  fs::remove_all(tampered);
  fs::copy(Shard(3, 3), tampered);
  std::string lines = ReadFile(tampered / "records.jsonl");
  const std::string needle = "\"frame\":2,";
  ASSERT_NE(lines.find(needle), std::string::npos) << lines.substr(0, 200);
  lines.replace(lines.find(needle), needle.size(), "\"frame\":1,");
  WriteFileAtomic(tampered / "records.jsonl", lines);
  r = Merge(out, {Shard(1, 3), Shard(2, 3), tampered});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("not of shard 3/3"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(EvalShard, BadShardArgumentExitsTwo) {
  for (const char* bad : {"0/3", "4/3", "1/0", "a/b", "1/3x", "2"}) {
    const RunResult r = RunRbpsim(std::string(kEval) + "--frames 2 --shard " + bad + " --out " +
                                  (Dir() / "bad").string());
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("expected I/N"), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace rbpsim
