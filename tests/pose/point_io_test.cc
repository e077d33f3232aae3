#include "pose/point_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "pose/net_config.h"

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

// A version 1.0 .npy file with header dict `dict` followed by `data_bytes` bytes of data.
std::string NpyBytes(const std::string& dict, size_t data_bytes) {
  std::string header = dict;
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = "\x93NUMPY\x01";
  out += '\0';
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>(header.size() >> 8);
  return out + header + std::string(data_bytes, '\0');
}

void ExpectInputErrorNamingFile(const fs::path& file, const std::string& what) {
  try {
    LoadPointCloud(file);
    FAIL() << file << " loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(PointIo, NpyShapeMustFitTheFileSize) {
  // 6148914691236517206 * 3 = 2^64 + 2: the element count wrapped to 2 and the
  // 8 data bytes passed the size check (then a segfault copying into 0 rows).
  // ...207 * 3 wraps to 5 (an 8-byte overflow of a 12-byte buffer, exit 0).
  for (const std::string rows : {"6148914691236517206", "6148914691236517207",
                                 "4611686018427387904", "99999999999999999999999"}) {
    const fs::path file = Tmp("huge_" + rows.substr(0, 4) + ".npy");
    WriteFileAtomic(
        file,
        NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (" + rows + ", 3), }", 8));
    ExpectInputErrorNamingFile(file, ".npy");
  }
  // float64 sizes count 8 bytes per element.
  const fs::path f8 = Tmp("short_f8.npy");
  WriteFileAtomic(f8, NpyBytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }", 24));
  ExpectInputErrorNamingFile(f8, "truncated");
  // The same header with all 48 bytes loads; (0, 3) is "no points".
  WriteFileAtomic(f8, NpyBytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }", 48));
  EXPECT_EQ(LoadPointCloud(f8).rows(), 2);
  const fs::path empty = Tmp("empty.npy");
  WriteFileAtomic(empty,
                  NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (0, 3), }", 0));
  ExpectInputErrorNamingFile(empty, "no points");
}

TEST(PointIo, LongNpyHeaderIsParsedWithoutRecursion) {
  // A v2 header with 60,000 spaces inside the shape tuple: the std::regex parser
  // overflowed the stack on it (exit 139; fuzz/regression/npy/).
  const std::string file =
      std::string(RBPSIM_SOURCE_DIR) + "/fuzz/regression/npy/regex_stack_overflow_header.npy";
  const Points3f p = LoadPointCloud(file);
  ASSERT_EQ(p.rows(), 1);
  EXPECT_FLOAT_EQ(p(0, 2), 0.7f);
  // Whatever follows the keys, a bad dtype or shape is still an error.
  const fs::path bad = Tmp("bad_shape.npy");
  WriteFileAtomic(bad,
                  NpyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (1, x3), }", 12));
  ExpectInputErrorNamingFile(bad, "without shape");
  WriteFileAtomic(bad, NpyBytes("{'descr': '<i4', 'fortran_order': False, 'shape': (1, 3), }", 12));
  ExpectInputErrorNamingFile(bad, "dtype");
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

// A config is outside input (checkpoints, --config): a network is allocated
// from it before any tensor is read, so huge widths, non-integers and numbers
// beyond int must be refused by name (issue 16). On the old reader a width of
// 10^6 passed and 1e10 or 2.5 were converted silently (1e10 is undefined
// behaviour, reported by UBSan).
TEST(NetConfig, HugeOrNonIntegerValuesAreRefused) {
  const nlohmann::json cpu = nlohmann::json::parse(NetConfig::Cpu().ToJson());
  auto error = [&](const char* key, const nlohmann::json& value) {
    nlohmann::json j = cpu;
    j[key] = value;
    try {
      NetConfig::FromJson(j.dump(), "ckpt.pt");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(error("face_hidden", 1000000), ::testing::HasSubstr("ckpt.pt: network config: "
                                                                  "face_hidden must be at most"));
  EXPECT_THAT(error("encoder", {24, 24, 48, 48, 1 << 20}),
              ::testing::HasSubstr("encoder width must be at most"));
  EXPECT_THAT(error("prior_points", 1 << 24), ::testing::HasSubstr("prior_points must be at most"));
  EXPECT_THAT(error("num_points", 1e10), ::testing::HasSubstr("\"num_points\" must be an integer"));
  EXPECT_THAT(error("num_points", 256.5), ::testing::HasSubstr("must be an integer"));
  EXPECT_THAT(error("num_points", 4294967552u), ::testing::HasSubstr("must be an integer"));
  EXPECT_THAT(error("head", {96, 48}), ::testing::HasSubstr("\"head\" must be a list of 3"));
  EXPECT_THAT(error("seman_channels", 5000),
              ::testing::HasSubstr("seman_channels must be at most"));
  EXPECT_EQ(error("face_hidden", 2048), "accepted");
  EXPECT_NO_THROW(NetConfig::Paper().Check());
}

}  // namespace
}  // namespace rbpsim::pose
