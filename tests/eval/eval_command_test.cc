// End-to-end: `rbpsim eval` over the smoke suite writes the three report files;
// bad input exits 2 with a message and leaves no output folder.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "core/fs.h"
#include "testing/run_rbpsim.h"
#include "testing/temp_dir.h"

namespace rbpsim {
namespace {

using ::rbpsim::testing::FreshTempDir;
using ::rbpsim::testing::RunRbpsim;
using ::rbpsim::testing::RunResult;

TEST(EvalCommand, OracleOnSmokeWritesTheReport) {
  const fs::path out = FreshTempDir("rbpsim_eval_command_test_oracle") / "run";
  const RunResult r = RunRbpsim(
      "--threads 2 eval --suite scenes/smoke.yaml --estimator oracle "
      "--frames 2 --gt-masks --out " +
      out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* file : {"records.jsonl", "records.csv", "metrics.json", "index.html"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  const auto doc = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(doc["run"]["estimator"], "oracle");
  EXPECT_EQ(doc["run"]["suite"], "smoke");
  EXPECT_EQ(doc["run"]["num_frames"], 2);
  const auto& overall = doc["overall"];
  EXPECT_GT(overall["counts"]["objects"].get<int>(), 0);
  // Zero noise: every pose AP is 100; IoU APs lose only the undetected objects
  // (precision 1 throughout, so AP = recall = 1 - failure rate).
  for (const char* key : {"5deg2cm", "5deg5cm", "10deg2cm", "10deg5cm", "10deg10cm"})
    EXPECT_NEAR(overall["percent"][key].get<double>(), 100.0, 1e-6) << key;
  const double recall = 100.0 * (1.0 - overall["counts"]["failure_rate"].get<double>());
  for (const char* key : {"IoU25", "IoU50", "IoU75", "IoU25_true", "IoU50_true", "IoU75_true"})
    EXPECT_NEAR(overall["percent"][key].get<double>(), recall, 1e-4) << key;
  // Running again replaces the earlier report.
  EXPECT_EQ(RunRbpsim("eval --suite scenes/smoke.yaml --frames 1 --out " + out.string()).exit_code,
            0);
}

TEST(EvalCommand, IcpOnOneSmokeFrame) {
  const fs::path out = FreshTempDir("rbpsim_eval_command_test_icp") / "run";
  const RunResult r =
      RunRbpsim("eval --suite scenes/smoke.yaml --estimator icp --frames 1 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(doc["run"]["estimator"], "icp");
  const auto& overall = doc["overall"];
  EXPECT_GT(overall["counts"]["predictions"].get<int>(), 0);
  // A smoke bound on accuracy, far below what icp gives on this frame (3 objects,
  // measured 2026-12-17: IoU25 100, 10deg10cm 50, median errors 11.8 deg and
  // 1.7 cm): a broken estimator (identity rotation, wrong frame, lost scale)
  // fails it, ordinary changes to icp do not.
  EXPECT_GE(overall["percent"]["IoU25"].get<double>(), 50.0);
  EXPECT_LE(overall["errors"]["rotation_deg"]["median"].get<double>(), 40.0);
  EXPECT_LE(overall["errors"]["translation_cm"]["median"].get<double>(), 5.0);
}

TEST(EvalCommand, BadInputExitsTwoAndWritesNothing) {
  const fs::path dir = FreshTempDir("rbpsim_eval_command_test_bad");
  RunResult r = RunRbpsim("eval --suite " + (dir / "missing.yaml").string() + " --out " +
                          (dir / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("missing.yaml"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "run"));
  r = RunRbpsim("eval --suite scenes/smoke.yaml --estimator magic --out " + (dir / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--estimator magic: unknown"), std::string::npos) << r.output;
  // rbp: without a path, or with a missing checkpoint (or in a build without LibTorch).
  for (const char* estimator : {"rbp:", "rbp:/nonexistent/model.pt"}) {
    r = RunRbpsim(std::string("eval --suite scenes/smoke.yaml --estimator ") + estimator +
                  " --out " + (dir / "run").string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("error:"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "run"));
  }
  r = RunRbpsim("eval --suite scenes/smoke.yaml --estimator icp --priors " + dir.string() +
                " --out " + (dir / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "run"));
  // An unrelated folder is never replaced.
  fs::create_directories(dir / "keep");
  WriteFileAtomic(dir / "keep" / "notes.txt", "mine");
  r = RunRbpsim("eval --suite scenes/smoke.yaml --frames 1 --out " + (dir / "keep").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(fs::exists(dir / "keep" / "notes.txt"));
}

#ifdef RBPSIM_EVAL_DATA
// Render two smoke frames to BOP and NOCS layouts, then evaluate the datasets.
TEST(EvalCommand, DatasetsInBothLayouts) {
  const fs::path dir = FreshTempDir("rbpsim_eval_command_test_data");
  const RunResult render = RunRbpsim(
      "render --scene scenes/smoke.yaml --frames 2 --format bop,nocs "
      "--out " +
      (dir / "render").string());
  ASSERT_EQ(render.exit_code, 0) << render.output;
  for (const char* layout : {"bop", "nocs"}) {
    SCOPED_TRACE(layout);
    const fs::path out = dir / (std::string("run_") + layout);
    const RunResult r = RunRbpsim("eval --estimator oracle --gt-masks --data " +
                                  (dir / "render" / layout).string() + " --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto doc = nlohmann::json::parse(ReadFile(out / "metrics.json"));
    EXPECT_GT(doc["overall"]["counts"]["objects"].get<int>(), 0);
    // Ground truth read back from files (BOP: mm, rounded): the zero-noise oracle
    // reproduces it, so every pose AP is 100.
    EXPECT_NEAR(doc["overall"]["percent"]["10deg2cm"].get<double>(), 100.0, 1e-6);
  }
  // The render root is accepted too (bop/ is found inside).
  EXPECT_EQ(RunRbpsim("eval --data " + (dir / "render").string() + " --out " +
                      (dir / "run_root").string())
                .exit_code,
            0);
}

TEST(EvalCommand, MalformedDatasetNamesTheFile) {
  const fs::path dir = FreshTempDir("rbpsim_eval_command_test_bad_data");
  ASSERT_EQ(RunRbpsim("render --scene scenes/smoke.yaml --frames 1 --format bop --out " +
                      (dir / "render").string())
                .exit_code,
            0);
  fs::path gt;
  for (const auto& e : fs::recursive_directory_iterator(dir / "render" / "bop"))
    if (e.path().filename() == "scene_gt.json") gt = e.path();
  ASSERT_FALSE(gt.empty());
  WriteFileAtomic(gt, "{\"0\": [");
  RunResult r = RunRbpsim("eval --data " + (dir / "render" / "bop").string() + " --out " +
                          (dir / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("scene_gt.json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "run"));
  r = RunRbpsim("eval --data " + dir.string() + " --out " + (dir / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("neither a BOP nor a NOCS-layout dataset"), std::string::npos)
      << r.output;
}

// A 2x2 mask_visib PNG in a 640x480 frame made ToObjectSamples read past the
// mask, and eval exited 0 with 100 % metrics; a non-integer image id in
// scene_gt.json was an internal error (exit 1). Both are input errors (exit 2).
TEST(EvalCommand, HostileDatasetFilesExitTwo) {
  const fs::path dir = FreshTempDir("rbpsim_eval_command_test_hostile_data");
  ASSERT_EQ(RunRbpsim("render --scene scenes/smoke.yaml --frames 1 --format bop --out " +
                      (dir / "render").string())
                .exit_code,
            0);
  fs::path mask, gt;
  for (const auto& e : fs::recursive_directory_iterator(dir / "render" / "bop")) {
    if (e.path().parent_path().filename() == "mask_visib" && mask.empty()) mask = e.path();
    if (e.path().filename() == "scene_gt.json") gt = e.path();
  }
  ASSERT_FALSE(mask.empty());
  const std::string eval = "eval --estimator oracle --gt-masks --data " +
                           (dir / "render" / "bop").string() + " --out " + (dir / "run").string();
  const std::string good_mask = ReadFile(mask);
  // An 8-bit grey 2x2 PNG, all 255 (made with Python's zlib and struct).
  const char kMask2x2[] =
      "\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR\x00\x00\x00\x02\x00\x00\x00\x02\x08\x00\x00"
      "\x00\x00\x57\xdd\x52\xf8\x00\x00\x00\x0eIDAT\x78\x9c\x63\xf8\xff\x9f\xe1\xff\x7f\x00"
      "\x0b\xfa\x03\xfd\xe0\x25\x8a\x10\x00\x00\x00\x00IEND\xae\x42\x60\x82";
  WriteFileAtomic(mask, std::string(kMask2x2, sizeof(kMask2x2) - 1));
  RunResult r = RunRbpsim(eval);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(mask.filename().string() + ": image is 2x2"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "run"));
  WriteFileAtomic(mask, good_mask);
  WriteFileAtomic(gt, "{\"first\": []}");
  r = RunRbpsim(eval);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("scene_gt.json: image id: \"first\""), std::string::npos) << r.output;
}
#endif

}  // namespace
}  // namespace rbpsim
