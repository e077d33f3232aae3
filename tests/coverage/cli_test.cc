// rbpsim coverage end to end: bad flags and suites exit 2 with a clear
// message and leave no output folder; a tiny run writes both files.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "testing/run_rbpsim.h"

namespace rbpsim {
namespace {

namespace fs = std::filesystem;
using testing::RunRbpsim;

class CoverageCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rbpsim_coverage_cli_" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Out() const { return (dir_ / "out").string(); }
  fs::path dir_;
};

const std::string kSuites = "--train scenes/train.yaml --test scenes/robustness.yaml";
const std::string kTiny = " --references 8 --tests 2 --points 512 --queries 128";

TEST_F(CoverageCli, BadFlagsExitTwoWithAMessage) {
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {kSuites + " --aug sideways", "unknown augmentation \"sideways\""},
      {kSuites + " --references 0", "--references must be in [1, 100000]"},
      {kSuites + " --tests -3", "--tests must be in [1, 100000]"},
      {kSuites + " --points 100 --queries 200", "query points must be in [1, 100]"},
      {kSuites + " --category chair", "chair"},
      {"--test scenes/robustness.yaml", "--train is required"},
      {kSuites + " --axis noise_level", "--axis needs --estimator"},
      {kSuites + " --estimator oracle --metric 11deg5cm", "unknown metric \"11deg5cm\""},
      {kSuites + " --estimator oracle --axis speed",
       "--axis speed: scenes/robustness.yaml has no such sweep axis"},
      {kSuites + " --estimator oracle --drop 0", "--drop must be in (0, 100)"},
      {kSuites + " --estimator sideways", "sideways"},
  };
  for (const Case& c : cases) {
    const auto r = RunRbpsim("coverage " + c.args + " --out " + Out());
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(Out())) << c.args;
  }
}

TEST_F(CoverageCli, BadSuitesExitTwoNamingTheFile) {
  const fs::path bad = dir_ / "bad.yaml";
  std::ofstream(bad) << "name: bad\nobjects:\n  radus: 3\n";
  auto r = RunRbpsim("coverage --train " + bad.string() + " --test scenes/robustness.yaml --out " +
                     Out());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.yaml:3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("radus"), std::string::npos) << r.output;
  r = RunRbpsim("coverage --train scenes/train.yaml --test " + (dir_ / "missing.yaml").string() +
                " --out " + Out());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("missing.yaml"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(Out()));
}

TEST_F(CoverageCli, RefusesToReplaceAnUnrelatedFolder) {
  fs::create_directories(Out());
  std::ofstream(fs::path(Out()) / "thesis.tex") << "x";
  const auto r = RunRbpsim("coverage " + kSuites + kTiny + " --category mug --out " + Out());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(fs::exists(fs::path(Out()) / "thesis.tex"));
}

TEST_F(CoverageCli, TinyRunWritesJsonAndHtml) {
  const auto r = RunRbpsim("--threads 1 coverage " + kSuites + kTiny +
                           " --aug all --category laptop --out " + Out());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(fs::path(Out()) / "coverage.json");
  const nlohmann::json doc = nlohmann::json::parse(in);
  EXPECT_EQ(doc["schema"], "rbpsim.coverage");
  EXPECT_EQ(doc["version"], 2);
  // Laptop groups: base, held-out, A2 strengths 1-3, three lid cells; three augmentations.
  EXPECT_EQ(doc["shapes"].size(), 8u * 3u);
  for (const auto& e : doc["shapes"]) {
    EXPECT_EQ(e["category"], "laptop");
    EXPECT_EQ(e["tests"], 2);
    EXPECT_EQ(e["chamfer_share"].size(), doc["thresholds"]["chamfer"].size());
    EXPECT_TRUE(e.contains("lid_gap_share"));
  }
  EXPECT_EQ(doc["conditions"].size(), 3u);
  // Examples under the last augmentation: the worst-covered and the median test shape, rendered.
  ASSERT_EQ(doc["examples"].size(), 2u);
  EXPECT_EQ(doc["examples"][0]["why"], "worst covered");
  EXPECT_GE(doc["examples"][0]["chamfer"].get<double>(),
            doc["examples"][1]["chamfer"].get<double>());
  EXPECT_EQ(doc["examples"][0]["test_png"].get<std::string>().rfind("data:image/png;base64,", 0),
            0u);
  EXPECT_FALSE(doc.contains("accuracy"));
  std::ifstream html(fs::path(Out()) / "coverage.html");
  const std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("<svg"), std::string::npos);
  EXPECT_EQ(page.find("<script"), std::string::npos);
  // Same flags, same bytes (timings live only in coverage.json's timing_s).
  const std::string again = (dir_ / "again").string();
  ASSERT_EQ(RunRbpsim("--threads 2 coverage " + kSuites + kTiny +
                      " --aug all --category laptop --out " + again)
                .exit_code,
            0);
  std::ifstream html2(fs::path(again) / "coverage.html");
  const std::string page2((std::istreambuf_iterator<char>(html2)),
                          std::istreambuf_iterator<char>());
  EXPECT_EQ(page, page2);
}

// The study with the oracle (fast): accuracy against coverage and one breaking
// point, each with the fields the page and the README rely on.
TEST_F(CoverageCli, EstimatorStudyWritesAccuracyAndBreakingPoints) {
  const auto r = RunRbpsim(
      "--threads 2 coverage " + kSuites + kTiny +
      " --aug nonlinear --category laptop --estimator oracle --eval-frames 3 --axis family "
      "--batch 2 --max-frames 8 --bootstrap 20 --out " +
      Out());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(fs::path(Out()) / "coverage.json");
  const nlohmann::json doc = nlohmann::json::parse(in);
  const auto& acc = doc["accuracy"];
  EXPECT_EQ(acc["estimator"], "oracle");
  EXPECT_EQ(acc["metric"], "10deg5cm");
  ASSERT_EQ(acc["entries"].size(), 2u);  // laptop, all
  EXPECT_EQ(acc["entries"][0]["category"], "laptop");
  EXPECT_EQ(acc["entries"][1]["category"], "all");
  const auto& e = acc["entries"][0];
  EXPECT_GT(e["trend"]["n"].get<int>(), 0);
  EXPECT_EQ(e["per_object"]["chamfer"].size(), e["trend"]["n"].get<size_t>());
  for (const auto& cd : e["per_object"]["chamfer"]) EXPECT_GT(cd.get<double>(), 0.0);
  const auto& bps = doc["breaking_points"];
  EXPECT_EQ(bps["estimator"], "oracle");
  ASSERT_EQ(bps["axes"].size(), 1u);
  const auto& b = bps["axes"][0];
  EXPECT_EQ(b["axis"], "family");
  EXPECT_TRUE(b["categorical"].get<bool>());
  EXPECT_LE(b["frames"].get<int>(), 8);
  EXPECT_FALSE(b["stop"].get<std::string>().empty());
  std::ifstream html(fs::path(Out()) / "coverage.html");
  const std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("Accuracy against coverage"), std::string::npos);
  EXPECT_NE(page.find("Breaking points"), std::string::npos);
  EXPECT_NE(page.find("Example shapes"), std::string::npos);
}

}  // namespace
}  // namespace rbpsim
