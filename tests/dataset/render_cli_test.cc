// `rbpsim render` end to end: the smoke suite writes both datasets, a rerun
// resumes, and bad input exits 2 with a located message and no output.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "testing/run_rbpsim.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using ::rbpsim::testing::RunResult;

RunResult Render(const std::string& args) { return ::rbpsim::testing::RunRbpsim("render " + args); }

class RenderCli : public ::testing::Test {
 protected:
  void SetUp() override {
    out_ = fs::temp_directory_path() / ("rbpsim_render_cli_" + std::to_string(::getpid()));
    fs::remove_all(out_);
  }
  void TearDown() override { fs::remove_all(out_); }
  std::string Source(const std::string& p) { return std::string(RBPSIM_SOURCE_DIR) + "/" + p; }
  fs::path out_;
};

TEST_F(RenderCli, SmokeSuiteWritesBopAndNocsAndResumes) {
  const std::string args = "--scene " + Source("scenes/smoke.yaml") + " --out " + out_.string();
  const RunResult first = Render(args + " --threads 2");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_THAT(first.output, HasSubstr("rendered 4 frames (0 already done) of 4"));
  for (const char* f :
       {"bop/camera.json", "bop/models/models_info.json", "bop/test/000000/scene_gt.json",
        "bop/test/000000/scene_gt_info.json", "bop/test/000000/depth/000003.png",
        "nocs/test/00000/0003_coord.png", "nocs/test/00000/0003_meta.txt", "rbpsim_render.json"})
    EXPECT_TRUE(fs::exists(out_ / f)) << f;
  const RunResult again = Render(args);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("rendered 0 frames (4 already done)"));
}

TEST_F(RenderCli, BadInputExitsTwoWithoutOutput) {
  const std::string out = " --out " + out_.string();
  RunResult r = Render("--scene " + Source("tests/scene/data/bad_unknown_key.yaml") + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("bad_unknown_key.yaml:4:3: camera_pose.radus: unknown key"));
  EXPECT_FALSE(fs::exists(out_));
  r = Render("--scene " + Source("tests/scene/data/bad_missing_mesh.yaml") + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("mesh file not found"));
  r = Render("--scene " + Source("scenes/smoke.yaml") + out + " --shard 3/2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("--shard"));
  r = Render("--scene " + Source("scenes/smoke.yaml") + out + " --format png");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("unknown format \"png\""));
  r = Render("--scene /no/such.yaml" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(out_));
  // A folder that is not a render is never written into.
  fs::create_directories(out_);
  {
    std::FILE* f = std::fopen((out_ / "precious.txt").c_str(), "w");
    std::fclose(f);
  }
  r = Render("--scene " + Source("scenes/smoke.yaml") + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("not an rbpsim render folder"));
}

}  // namespace
