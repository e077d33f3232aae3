#include "dataset/render_job.h"

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>

#include "core/fs.h"
#include "core/log.h"
#include "dataset/bop_reader.h"
#include "dataset/nocs_reader.h"

namespace rbpsim::dataset {
namespace {

scene::Suite Suite(uint64_t seed = 4) {
  scene::Suite s = scene::ParseSuite(R"(
frames: 3
camera: {K: [295.5, 295.1, 161.3, 122.1], width: 320, height: 240}
objects: {count: [2, 4], triangles: 1000}
occluders: {probability: 0.5, visib_fract: [0.4, 0.7]}
sensor: {preset: kinect_v1}
segmentation: {miss_prob: 0.1, dilate_px: [-1, 2], jitter_px: 1}
sweep: {axes: {noise_level: [0.5, 1.5]}}
)",
                                     "job_test.yaml");
  s.seed = seed;
  return s;
}

// Relative path -> bytes of every dataset file under root (the manifest, which
// says when each shard finished, and its lock file are the render's own).
std::map<std::string, std::string> Tree(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string name = fs::relative(e.path(), root).string();
    if (e.is_regular_file() && name != "rbpsim_render.json" && name != "rbpsim_render.lock")
      out[name] = ReadFile(e.path());
  }
  return out;
}

nlohmann::json Manifest(const fs::path& root) {
  return nlohmann::json::parse(ReadFile(root / "rbpsim_render.json"));
}

std::vector<std::string> Names(const std::vector<Shard>& shards) {
  std::vector<std::string> names;
  for (const Shard& s : shards) names.push_back(s.ToString());
  return names;
}

class RenderJob : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / fmt::format("rbpsim_job_test_{}", ::getpid());
    fs::remove_all(base_);
  }
  void TearDown() override { fs::remove_all(base_); }
  RenderJobOptions Options(const std::string& name) {
    RenderJobOptions o;
    o.out = base_ / name;
    o.bop = o.nocs = true;
    return o;
  }
  fs::path base_;
};

TEST_F(RenderJob, ShardsAndThreadsGiveTheUnshardedFiles) {
  const scene::Suite suite = Suite();
  RenderJobResult whole;
  {
    ThreadLimit one(1);
    whole = RunRenderJob(suite, Options("whole"));
  }
  EXPECT_EQ(whole.suite_frames, 6);
  EXPECT_EQ(whole.rendered, 6);
  EXPECT_EQ(whole.scenes_finalized, 2);
  RenderJobOptions a = Options("sharded"), b = Options("sharded");
  a.shard = {0, 2};
  b.shard = {1, 2};
  {
    ThreadLimit two(2);
    const RenderJobResult ra = RunRenderJob(suite, a);
    EXPECT_EQ(ra.rendered, 3);
    EXPECT_EQ(ra.scenes_finalized, 0);  // scenes are incomplete until shard 2 is done
    EXPECT_FALSE(fs::exists(base_ / "sharded/bop/models/models_info.json"));
    const RenderJobResult rb = RunRenderJob(suite, b);
    EXPECT_EQ(rb.rendered, 3);
    EXPECT_EQ(rb.scenes_finalized, 2);
  }
  const auto t_whole = Tree(base_ / "whole"), t_sharded = Tree(base_ / "sharded");
  EXPECT_GT(t_whole.size(), 50u);
  EXPECT_EQ(t_whole.size(), t_sharded.size());
  for (const auto& [path, bytes] : t_whole) {
    ASSERT_TRUE(t_sharded.count(path)) << path;
    EXPECT_TRUE(t_sharded.at(path) == bytes) << path;
  }
  // The manifests describe the same render and say which shards finished.
  nlohmann::json m_whole = Manifest(base_ / "whole"), m_sharded = Manifest(base_ / "sharded");
  EXPECT_EQ(m_whole["shards_done"].size(), 1u);
  EXPECT_EQ(m_whole["shards_done"]["1/1"]["frames"], 6);
  EXPECT_EQ(m_sharded["shards_done"].size(), 2u);
  EXPECT_EQ(m_sharded["shards_done"]["1/2"]["rendered"], 3);
  EXPECT_EQ(m_sharded["shards_done"]["2/2"]["frames"], 3);
  m_whole.erase("shards_done");
  m_sharded.erase("shards_done");
  EXPECT_EQ(m_whole, m_sharded);
  // The datasets read back.
  EXPECT_EQ(BopReader(base_ / "whole/bop").Images().size(), 6u);
  EXPECT_EQ(NocsReader(base_ / "whole/nocs").Images().size(), 6u);
}

TEST_F(RenderJob, SameSeedSameFilesAndResumeSkipsFinishedFrames) {
  RenderJobOptions o = Options("a");
  o.max_frames = 4;
  RunRenderJob(Suite(), o);
  RenderJobOptions o2 = Options("b");
  o2.max_frames = 4;
  RunRenderJob(Suite(), o2);
  const auto first = Tree(base_ / "a");
  EXPECT_EQ(first, Tree(base_ / "b"));
  // Interrupted frame: its fragment and a mask are gone; a rerun redoes only it.
  fs::remove(base_ / "a/bop/test/000001/rbpsim_frames/000000.json");
  fs::remove(base_ / "a/bop/test/000001/mask_visib/000000_000000.png");
  fs::remove(base_ / "a/bop/test/000001/scene_gt.json");
  const RenderJobResult again = RunRenderJob(Suite(), o);
  EXPECT_EQ(again.skipped, 3);
  EXPECT_EQ(again.rendered, 1);
  EXPECT_EQ(Tree(base_ / "a"), first);
  // Another seed differs, and is refused in the same folder.
  RenderJobOptions o3 = Options("c");
  o3.max_frames = 4;
  RunRenderJob(Suite(5), o3);
  EXPECT_NE(Tree(base_ / "c"), first);
  EXPECT_THROW(RunRenderJob(Suite(5), o), InputError);
}

TEST_F(RenderJob, BadOptionsAreInputErrors) {
  RenderJobOptions o = Options("x");
  o.shard = {2, 2};
  EXPECT_THROW(RunRenderJob(Suite(), o), InputError);
  o = Options("x");
  o.bop = o.nocs = false;
  EXPECT_THROW(RunRenderJob(Suite(), o), InputError);
  o = Options("x");
  o.nocs = false;
  o.exr = true;
  EXPECT_THROW(RunRenderJob(Suite(), o), InputError);
}

// The manifest lists finished shards; MissingShards answers for any split,
// counting a shard done when a finished shard of a coarser split covers it.
TEST_F(RenderJob, ManifestSaysWhichShardsAreDone) {
  const scene::Suite suite = Suite();
  RenderJobOptions o = Options("status");
  EXPECT_THROW(MissingShards(suite, o, 4), InputError);  // nothing rendered yet
  o.shard = {1, 4};                                      // "2/4": frames 1, 5
  RunRenderJob(suite, o);
  EXPECT_EQ(Names(MissingShards(suite, o, 4)), (std::vector<std::string>{"1/4", "3/4", "4/4"}));
  EXPECT_EQ(Names(MissingShards(suite, o, 2)), (std::vector<std::string>{"1/2", "2/2"}));
  o.shard = {1, 2};  // frames 1, 3, 5: covers 2/4 and 4/4
  RunRenderJob(suite, o);
  EXPECT_EQ(Names(MissingShards(suite, o, 4)), (std::vector<std::string>{"1/4", "3/4"}));
  EXPECT_EQ(Names(MissingShards(suite, o, 8)),
            (std::vector<std::string>{"1/8", "3/8", "5/8", "7/8"}));
  o.shard = {0, 1};  // a whole rerun: renders nothing new, completes every split
  EXPECT_EQ(RunRenderJob(suite, o).rendered, 3);
  EXPECT_TRUE(MissingShards(suite, o, 4).empty());
  EXPECT_TRUE(MissingShards(suite, o, 3).empty());
  // Another suite in the folder is refused.
  EXPECT_THROW(MissingShards(Suite(9), o, 4), InputError);
}

}  // namespace
}  // namespace rbpsim::dataset
