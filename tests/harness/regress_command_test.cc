// End to end: `rbpsim eval` twice and `rbpsim regress` on the result, as CI
// runs it: an unchanged run passes (exit 0), the oracle with 5 deg rotation
// noise against a 2 deg baseline fails on rotation metrics only (exit 1, JSON
// and Markdown written), mismatched or unreadable folders exit 2.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "core/fs.h"
#include "testing/records_text.h"
#include "testing/run_rbpsim.h"

namespace rbpsim {
namespace {

using ::rbpsim::testing::RunRbpsim;
using ::rbpsim::testing::RunResult;

const fs::path& Dir() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / "rbpsim_regress_command_test";
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

// An oracle eval of the first `frames` frames of scenes/ci.yaml (cached per name).
fs::path Eval(const std::string& name, const std::string& args, int frames = 24) {
  const fs::path out = Dir() / name;
  if (fs::exists(out / "metrics.json")) return out;
  const RunResult r = RunRbpsim(
      "--threads 2 eval --suite scenes/ci.yaml --estimator oracle "
      "--frames " +
      std::to_string(frames) + " " + args + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return out;
}

std::string Regress(const fs::path& baseline, const fs::path& run, const std::string& extra = "") {
  return "regress --baseline " + baseline.string() + " --run " + run.string() + " " + extra;
}

TEST(RegressCommand, UnchangedRunPasses) {
  const fs::path a = Eval("rot2", "--oracle-rot-deg 2");
  const fs::path b = Eval("rot2_again", "--oracle-rot-deg 2");
  const RunResult r = RunRbpsim(Regress(a, b));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("PASS"), std::string::npos) << r.output;
}

TEST(RegressCommand, LatencyIsReportedAndGatedOnlyWhenAsked) {
  const fs::path a = Eval("rot2", "--oracle-rot-deg 2");
  const fs::path b = Eval("rot2_again", "--oracle-rot-deg 2");
  RunResult r = RunRbpsim(Regress(a, b));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("latency per object (median): baseline "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not gated"), std::string::npos) << r.output;
  // A ratio no real run can meet fails the gate on latency alone.
  r = RunRbpsim(Regress(a, b, "--max-latency-ratio 0.000001"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("FAIL at --max-latency-ratio"), std::string::npos) << r.output;
  r = RunRbpsim(Regress(a, b, "--max-latency-ratio 1000000"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // A baseline written before records carried latency (as the committed one):
  // reported as not recorded, and a latency gate on it is refused, not passed.
  const fs::path old = Dir() / "no_latency";
  fs::remove_all(old);
  fs::copy(a, old);
  WriteFileAtomic(old / "records.jsonl",
                  ::rbpsim::testing::JsonlWithoutLatency(ReadFile(a / "records.jsonl")));
  r = RunRbpsim(Regress(old, b));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("baseline not recorded"), std::string::npos) << r.output;
  r = RunRbpsim(Regress(old, b, "--max-latency-ratio 2"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(
      r.output.find((old / "records.jsonl").string() + ": --max-latency-ratio needs latency_ms"),
      std::string::npos)
      << r.output;
  r = RunRbpsim(Regress(a, b, "--max-latency-ratio -1"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST(RegressCommand, MoreRotationNoiseFailsOnRotationMetrics) {
  const fs::path a = Eval("rot2", "--oracle-rot-deg 2");
  const fs::path b = Eval("rot5", "--oracle-rot-deg 5");
  const fs::path out = Dir() / "gate";
  const RunResult r = RunRbpsim(Regress(a, b, "--out " + out.string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("FAIL: worse on"), std::string::npos) << r.output;
  const auto doc = nlohmann::json::parse(ReadFile(out / "regress.json"));
  EXPECT_EQ(doc["schema"], "rbpsim.regress");
  EXPECT_TRUE(doc["failed"].get<bool>());
  std::set<std::string> failed;
  for (const auto& m : doc["metrics"])
    if (m["verdict"] == "FAIL") failed.insert(m["name"].get<std::string>());
  EXPECT_TRUE(failed.count("5deg2cm")) << r.output;
  for (const char* other : {"IoU25", "IoU50", "IoU75", "IoU25_true", "IoU50_true", "IoU75_true"})
    EXPECT_FALSE(failed.count(other)) << other << "\n" << r.output;
  EXPECT_NE(ReadFile(out / "regress.md").find("| 5deg2cm |"), std::string::npos);
  // The verdict links the side-by-side page, written with it.
  EXPECT_EQ(doc["compare"], "compare/index.html");
  EXPECT_NE(ReadFile(out / "regress.md").find("(compare/index.html)"), std::string::npos);
  const auto compare = nlohmann::json::parse(ReadFile(out / "compare" / "compare.json"));
  EXPECT_EQ(compare["runs"].size(), 2u);
  EXPECT_TRUE(compare["metrics"][6]["differences"][1]["paired"].get<bool>());
  EXPECT_LT(compare["metrics"][6]["differences"][1]["difference"].get<double>(), 0);
  EXPECT_NE(ReadFile(out / "compare" / "index.html").find("5deg2cm"), std::string::npos);
  // Latency is reported (both runs recorded it), not gated.
  EXPECT_TRUE(doc["latency"]["run_ms_median"].is_number());
  EXPECT_FALSE(doc["latency"]["failed"].get<bool>());
  // The reverse is an improvement: reported, never failed.
  const RunResult back = RunRbpsim(Regress(b, a));
  EXPECT_EQ(back.exit_code, 0) << back.output;
  EXPECT_NE(back.output.find("better on"), std::string::npos) << back.output;
}

TEST(RegressCommand, MismatchedOrUnreadableFoldersExitTwo) {
  const fs::path a = Eval("rot2", "--oracle-rot-deg 2");
  const fs::path fewer = Eval("rot2_6frames", "--oracle-rot-deg 2", 6);
  RunResult r = RunRbpsim(Regress(a, fewer));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("num_frames"), std::string::npos) << r.output;
  const fs::path seed = Eval("rot2_seed5", "--oracle-rot-deg 2 --seed 5", 6);
  r = RunRbpsim(Regress(fewer, seed));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("run.seed"), std::string::npos) << r.output;
  r = RunRbpsim(Regress(a, Dir() / "missing"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("missing"), std::string::npos) << r.output;
  // A truncated records.jsonl names the file and line.
  const fs::path broken = Dir() / "broken";
  fs::remove_all(broken);
  fs::copy(a, broken);
  WriteFileAtomic(broken / "records.jsonl", ReadFile(a / "records.jsonl") + "{\"suite\": \n");
  r = RunRbpsim(Regress(a, broken));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("records.jsonl:"), std::string::npos) << r.output;
  // --out never replaces an unrelated folder.
  fs::create_directories(Dir() / "keep");
  WriteFileAtomic(Dir() / "keep" / "notes.txt", "mine");
  r = RunRbpsim(Regress(a, a, "--out " + (Dir() / "keep").string()));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(fs::exists(Dir() / "keep" / "notes.txt"));
  r = RunRbpsim(Regress(a, a, "--confidence 1.5"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

}  // namespace
}  // namespace rbpsim
