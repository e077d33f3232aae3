#include "pose/point_io.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/fs.h"
#include "pose/net_config.h"
#include "pose/pickle_reader.h"

namespace rbpsim::pose {
namespace {

fs::path Tmp(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("rbpsim_point_io_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

TEST(PointIo, TextAndNpyRoundTrip) {
  WriteFileAtomic(Tmp("a.txt"), "# header\n0.1 0.2 0.3\n\n-1,2,3e-1\n");
  const Points3f p = LoadPointCloud(Tmp("a.txt"));
  ASSERT_EQ(p.rows(), 2);
  EXPECT_FLOAT_EQ(p(0, 1), 0.2f);
  EXPECT_FLOAT_EQ(p(1, 2), 0.3f);
  SaveNpy(Tmp("a.npy"), p);
  const Points3f q = LoadPointCloud(Tmp("a.npy"));
  EXPECT_EQ(p, q);
  // Committed fixture, written by numpy.
  const Points3f f = LoadPointCloud(std::string(RBPSIM_SOURCE_DIR) +
                                    "/tests/pose/data/official_small/points_0.npy");
  EXPECT_EQ(f.rows(), 256);
}

TEST(PointIo, BadFilesNameTheFileAndLine) {
  WriteFileAtomic(Tmp("b.txt"), "0 0 0\n1 2\n");
  try {
    LoadPointCloud(Tmp("b.txt"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("b.txt:2"), std::string::npos) << e.what();
  }
  WriteFileAtomic(Tmp("c.txt"), "0 0 zero\n");
  EXPECT_THROW(LoadPointCloud(Tmp("c.txt")), InputError);
  std::string npy = ReadFile(Tmp("a.npy"));
  WriteFileAtomic(Tmp("t.npy"), npy.substr(0, npy.size() - 5));
  EXPECT_THROW(LoadPointCloud(Tmp("t.npy")), InputError);
  EXPECT_THROW(LoadPointCloud(Tmp("missing.npy")), InputError);
}

TEST(PickleReader, TruncatedPickleIsAnInputError) {
  // PROTO 2, EMPTY_DICT, then the stream ends without STOP.
  EXPECT_THROW(ParseStateDictPickle(std::string("\x80\x02}", 3), "x.pth"), InputError);
  // PROTO 2, EMPTY_DICT, STOP: a valid empty dict.
  EXPECT_TRUE(ParseStateDictPickle(std::string("\x80\x02}.", 4), "x.pth").empty());
}

TEST(NetConfig, PresetsAndJsonRoundTrip) {
  const NetConfig paper = NetConfig::Paper();
  EXPECT_EQ(paper.FeatDim(), 1286);
  EXPECT_EQ(paper.FuseDim(), 1830);
  EXPECT_EQ(paper.Level1Points(), 257);
  EXPECT_EQ(paper.Level2Points(), 64);
  EXPECT_EQ(paper.NeighborsAt(1), 10);
  EXPECT_EQ(paper.NeighborsAt(2), 8);
  const NetConfig cpu = NetConfig::Cpu();
  EXPECT_EQ(NetConfig::FromJson(cpu.ToJson(), "x"), cpu);
  EXPECT_THROW(NetConfig::FromPreset("gpu"), InputError);
  EXPECT_THROW(NetConfig::FromJson("{\"preset\": 1}", "x"), InputError);
  NetConfig bad = paper;
  bad.num_points = 40;
  EXPECT_THROW(bad.Check(), InputError);
}

}  // namespace
}  // namespace rbpsim::pose
