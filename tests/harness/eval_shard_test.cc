// End to end: `rbpsim eval --shard I/N` on every shard and `rbpsim merge` give
// the folder the unsharded eval writes (records byte-identical but for each
// object's measured latency_ms, every metric equal); merging shards of other
// runs (another seed, mask source, frame set, split, build, or estimator: oracle
// options, exec: command, timeout or script, torchscript: model or priors), a
// missing or a doubled shard exits 2 naming it.

#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "core/fs.h"
#include "testing/python.h"
#include "testing/records_text.h"
#include "testing/run_rbpsim.h"
#include "testing/temp_dir.h"

namespace rbpsim {
namespace {

using ::rbpsim::testing::CsvWithoutLatency;
using ::rbpsim::testing::JsonlWithoutLatency;
using ::rbpsim::testing::PythonHas;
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
  EXPECT_EQ(JsonlWithoutLatency(ReadFile(merged / "records.jsonl")),
            JsonlWithoutLatency(ReadFile(unsharded / "records.jsonl")));
  EXPECT_EQ(CsvWithoutLatency(ReadFile(merged / "records.csv")),
            CsvWithoutLatency(ReadFile(unsharded / "records.csv")));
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

// A damaged or hostile shard folder is an input error naming its file: not an
// escaped nlohmann exception (1e309, a seed of the wrong type), not an
// assertion or UB (metrics.json without "run"), not gigabytes of frame or
// shard lists from a declared count (found reading ReadShardFolder for the
// sanitizer run, issue 16; each case exited 1 or aborted before).
TEST(EvalShard, DamagedShardFilesExitTwoNamingTheFile) {
  const fs::path out = Dir() / "refused_damaged";
  struct Case {
    const char* file;
    std::function<void(json*)> edit;  // on the parsed file; null: `raw` replaces the text
    std::string raw;
    const char* what;
  };
  const std::vector<Case> cases = {
      {"shard.json", nullptr, R"({"schema": "rbpsim.eval_shard", "frames": 1e309})",
       "malformed JSON"},
      {"metrics.json", [](json* j) { j->erase("run"); }, "", "\"run\" missing"},
      {"metrics.json", [](json* j) { (*j)["run"]["seed"] = "x"; }, "", "run.seed"},
      {"metrics.json", [](json* j) { (*j)["run"]["suite"] = 3; }, "", "run.suite"},
      {"shard.json", [](json* j) { (*j)["frames_total"] = 2147483647; }, "", "frames, but shard"},
      {"shard.json", [](json* j) { (*j)["frames_total"] = 4294967302; }, "",
       "must be an integer from"},
      {"shard.json", [](json* j) { (*j)["frames_total"] = -6; }, "", "negative"},
  };
  for (size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const fs::path bad = Dir() / ("damaged" + std::to_string(k));
    fs::remove_all(bad);
    fs::copy(Shard(3, 3), bad);
    std::string text = c.raw;
    if (c.edit) {
      json j = json::parse(ReadFile(bad / c.file));
      c.edit(&j);
      text = j.dump();
    }
    WriteFileAtomic(bad / c.file, text);
    const RunResult r = Merge(out, {Shard(1, 3), Shard(2, 3), bad});
    EXPECT_EQ(r.exit_code, 2) << c.what << ": " << r.output;
    EXPECT_NE(r.output.find(c.what), std::string::npos) << r.output;
    EXPECT_NE(r.output.find((bad / c.file).string()), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
  // A declared split of 2^31 - 1 shards: the error names a few missing ones.
  const fs::path wide = Dir() / "damaged_wide";
  fs::remove_all(wide);
  fs::copy(Shard(1, 3), wide);
  // Keep frame 0's records only: shard 1 of that split owns no other frame.
  std::string kept;
  int records = 0;
  std::istringstream lines(ReadFile(wide / "records.jsonl"));
  for (std::string line; std::getline(lines, line);) {
    if (line.find("\"frame\":0,") == std::string::npos) continue;
    kept += line + "\n";
    ++records;
  }
  ASSERT_GT(records, 0);
  WriteFileAtomic(wide / "records.jsonl", kept);
  json manifest = json::parse(ReadFile(wide / "shard.json"));
  manifest["shard_count"] = 2147483647;
  manifest["frames"] = 1;
  manifest["records"] = records;
  WriteFileAtomic(wide / "shard.json", manifest.dump());
  const RunResult r = Merge(out, {wide});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("shards 2/2147483647, 3/2147483647"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(", ... missing"), std::string::npos) << r.output;
  EXPECT_LT(r.output.size(), 2000u);
}

// A child answering a fixed box; `size` makes two versions of the script differ.
std::string FixedChild(double size) {
  return "import json, sys\nfor line in sys.stdin:\n    req = json.loads(line)\n"
         "    print(json.dumps({'id': req['id'], 'R': [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "
         "'t': req['points'][0], 's': [" +
         std::to_string(size) + "] * 3}), flush=True)\n";
}

// Shard I/2 of the first 4 ci.yaml frames with `estimator` and `args`, always run
// afresh (the scripts and models it reads change between calls).
fs::path ShardOf(const std::string& name, int i, const std::string& estimator,
                 const std::string& args = "") {
  const fs::path out = Dir() / name;
  fs::remove_all(out);
  const RunResult r =
      RunRbpsim("--threads 2 eval --suite scenes/ci.yaml --frames 4 --estimator '" + estimator +
                "' --shard " + std::to_string(i) + "/2 " + args + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return out;
}

void ExpectRefused(const fs::path& a, const fs::path& b, const std::string& what) {
  const fs::path out = Dir() / "refused_identity";
  const RunResult r = Merge(out, {a, b});
  EXPECT_EQ(r.exit_code, 2) << what << ": " << r.output;
  EXPECT_NE(r.output.find("another run than"), std::string::npos) << what << ": " << r.output;
  EXPECT_NE(r.output.find("estimator"), std::string::npos) << what << ": " << r.output;
  EXPECT_FALSE(fs::exists(out)) << what;
}

TEST(EvalShard, ExecShardsMergeOnlyWithTheSameCommandTimeoutAndScript) {
  if (!PythonHas("json")) GTEST_SKIP() << "no /usr/bin/python3";
  const fs::path script = Dir() / "child.py";
  WriteFileAtomic(script, FixedChild(0.1));
  const std::string exec = "exec:/usr/bin/python3 " + script.string();
  const fs::path first = ShardOf("exec1", 1, exec);
  const fs::path second = ShardOf("exec2", 2, exec);
  const fs::path merged = Dir() / "exec_merged";
  const RunResult ok = Merge(merged, {first, second});
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_EQ(json::parse(ReadFile(merged / "metrics.json"))["run"]["num_frames"], 4);
  fs::remove_all(merged);
  // Shards render no example frames (the worst objects are the whole run's).
  EXPECT_FALSE(fs::exists(first / "examples.json"));

  ExpectRefused(first, ShardOf("exec_cmd", 2, "exec:/usr/bin/python3 -u " + script.string()),
                "another command");
  ExpectRefused(first, ShardOf("exec_timeout", 2, exec, "--exec-timeout 30"), "another timeout");
  WriteFileAtomic(script, FixedChild(0.2));  // the same command, an edited script
  ExpectRefused(first, ShardOf("exec_script", 2, exec), "another script");
}

TEST(EvalShard, TorchscriptShardsMergeOnlyWithTheSameModelAndPriors) {
  if (!RBPSIM_BINARY_HAS_TORCH)
    GTEST_SKIP() << "rbpsim built without LibTorch (RBPSIM_WITH_TORCH=OFF)";
  if (!PythonHas("torch")) GTEST_SKIP() << "/usr/bin/python3 cannot import torch (python3-torch)";
  const fs::path model = Dir() / "model.pt", maker = Dir() / "make_model.py";
  // The size is baked into the scripted module as a constant.
  auto make = [&](const char* size) {
    WriteFileAtomic(maker, std::string(R"(import sys, torch
class Box(torch.nn.Module):
    def forward(self, points, category, prior):
        return torch.eye(3), points.mean(0), torch.full([3], )") +
                               size + R"() + 0 * prior.sum()
torch.jit.save(torch.jit.script(Box()), sys.argv[1])
)");
    ASSERT_EQ(std::system(("/usr/bin/python3 " + maker.string() + " " + model.string()).c_str()),
              0);
  };
  make("0.1");
  const std::string ts = "torchscript:" + model.string();
  const fs::path first = ShardOf("ts1", 1, ts);
  // The priors by content: a copy elsewhere is the same run, a changed one is not.
  const fs::path priors = Dir() / "priors_copy";
  fs::remove_all(priors);
  fs::copy(std::string(RBPSIM_SOURCE_DIR) + "/assets/priors", priors, fs::copy_options::recursive);
  const fs::path merged = Dir() / "ts_merged";
  const RunResult ok = Merge(merged, {first, ShardOf("ts2", 2, ts, "--priors " + priors.string())});
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  fs::remove_all(merged);
  WriteFileAtomic(priors / "extra.txt", "changed");
  ExpectRefused(first, ShardOf("ts_priors", 2, ts, "--priors " + priors.string()), "other priors");
  make("0.2");  // the same path, another model
  ExpectRefused(first, ShardOf("ts_model", 2, ts), "another model");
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
