// EXR and 16-bit PNG round trips (bit-exact), channel naming, bad files, and
// the preview images' colour rules.

#include "dataset/image_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

#include "core/error.h"
#include "core/rng.h"
#include "dataset/preview.h"

namespace rbpsim::dataset {
namespace {

class ImageIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rbpsim_image_io_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

template <typename T>
bool SameBits(const Image<T>& a, const Image<T>& b) {
  return a.width == b.width && a.height == b.height && a.channels == b.channels &&
         std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(T)) == 0;
}

DepthImage Gradient(int w, int h) {
  DepthImage depth(w, h, 1, 0.0f);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u)
      depth.at(u, v) = (u + v) % 7 == 0 ? 0.0f : 0.3f + 0.001f * u + 1e-7f * v;
  }
  return depth;
}

TEST_F(ImageIo, DepthExrRoundTripIsBitExact) {
  const DepthImage depth = Gradient(67, 45);  // odd sizes: no tiling assumptions
  WriteDepthExr(dir_ / "d.exr", depth);
  EXPECT_TRUE(SameBits(ReadDepthExr(dir_ / "d.exr"), depth));
  // The channel is called Z: reading it as colour fails and names the channels.
  try {
    ReadNocsExr(dir_ / "d.exr");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no channel \"R\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Z"), std::string::npos) << e.what();
  }
}

TEST_F(ImageIo, NocsExrRoundTripIsBitExact) {
  Image<float> nocs(33, 20, 3, 0.0f);
  Rng rng(7);
  for (float& x : nocs.data) x = static_cast<float>(rng.Uniform(0.0, 1.0));
  nocs.data[5] = std::numeric_limits<float>::denorm_min();  // lossless, even denormals
  WriteNocsExr(dir_ / "n.exr", nocs);
  EXPECT_TRUE(SameBits(ReadNocsExr(dir_ / "n.exr"), nocs));
  // Any channel subset in any order.
  const Image<float> b = ReadExr(dir_ / "n.exr", {"B"});
  EXPECT_EQ(b.channels, 1);
  EXPECT_EQ(b.at(4, 3), nocs.at(4, 3, 2));
}

TEST_F(ImageIo, BadExrInputThrowsInputError) {
  EXPECT_THROW(ReadDepthExr(dir_ / "missing.exr"), InputError);
  WriteFileAtomic(dir_ / "junk.exr", "this is not an exr file at all");
  EXPECT_THROW(ReadDepthExr(dir_ / "junk.exr"), InputError);
  // Truncated file.
  WriteDepthExr(dir_ / "d.exr", Gradient(40, 30));
  const std::string bytes = ReadFile(dir_ / "d.exr");
  WriteFileAtomic(dir_ / "cut.exr", bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(ReadDepthExr(dir_ / "cut.exr"), InputError);
  EXPECT_THROW(WriteExr(dir_ / "x.exr", Image<float>(4, 4, 2), {"R", "R"}), InputError);
  EXPECT_THROW(WriteExr(dir_ / "x.exr", Image<float>(4, 4, 2), {"R"}), InputError);
  EXPECT_THROW(WriteDepthExr(dir_ / "x.exr", DepthImage()), InputError);
  EXPECT_FALSE(fs::exists(dir_ / "x.exr"));
}

TEST_F(ImageIo, LabelPng16RoundTripKeepsFullRange) {
  LabelImage ids(50, 31, 1, 0);
  for (size_t i = 0; i < ids.data.size(); ++i) ids.data[i] = static_cast<uint16_t>(i * 2654435761u);
  ids.data[0] = 65535;
  ids.data[1] = 0;
  WriteLabelPng16(dir_ / "ids.png", ids);
  EXPECT_TRUE(SameBits(ReadLabelPng16(dir_ / "ids.png"), ids));
}

TEST_F(ImageIo, BadPngInputThrowsInputError) {
  EXPECT_THROW(ReadLabelPng16(dir_ / "missing.png"), InputError);
  WriteFileAtomic(dir_ / "junk.png", "not a png");
  EXPECT_THROW(ReadLabelPng16(dir_ / "junk.png"), InputError);
  // An 8-bit PNG is not an id map.
  WritePreviewPng(dir_ / "rgb.png", Image<uint8_t>(8, 8, 3, 100));
  EXPECT_THROW(ReadLabelPng16(dir_ / "rgb.png"), InputError);
  EXPECT_THROW(WriteLabelPng16(dir_ / "e.png", LabelImage()), InputError);
}

// A file that declares a huge image is refused from its header, before the
// decoder allocates it (issue 16). The inputs are the fuzz regression files.
std::string Regression(const std::string& name) {
  return ReadFile(fs::path(RBPSIM_SOURCE_DIR) / "fuzz/regression" / name);
}

void ExpectInputErrorSaying(const std::function<void()>& read, const std::string& what) {
  try {
    read();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST_F(ImageIo, HugeDeclaredPngIsRefusedBeforeDecoding) {
  // 138 bytes declaring 30000 x 30000 16-bit pixels: OpenCV used to allocate
  // 1.8 GB first (exit 1 "Insufficient memory" under a 1.5 GB ulimit -v).
  // (dataset/bop_png.h's decoders call the same CheckPngHeader first.)
  const std::string bytes = Regression("png/huge_ihdr_16bit");
  ExpectInputErrorSaying([&] { CheckPngHeader(bytes, "big.png"); }, "30000 x 30000 pixels");
  ExpectInputErrorSaying([&] { CheckPngHeader(Regression("png/huge_ihdr_8bit_rgb"), "big.png"); },
                         "at most 8192 per side");
  WriteFileAtomic(dir_ / "big.png", bytes);
  ExpectInputErrorSaying([&] { ReadLabelPng16(dir_ / "big.png"); }, "big.png: PNG of 30000");
  // Not a PNG at all (a BMP or JPEG would reach other decoders): refused by name.
  ExpectInputErrorSaying([&] { CheckPngHeader("BM not a png, not at all......", "x.png"); },
                         "x.png: not a PNG file");
}

TEST_F(ImageIo, HugeDeclaredExrDataWindowIsRefused) {
  // ...and an attribute whose declared size runs past the end of the file (59
  // bytes; OpenEXR allocated the declared 1.6 GB first, found by fuzz_exr).
  for (const char* name :
       {"exr/huge_data_window", "exr/overflowing_data_window", "exr/attribute_size_past_end"}) {
    WriteFileAtomic(dir_ / "big.exr", Regression(name));
    EXPECT_THROW(ReadDepthExr(dir_ / "big.exr"), InputError) << name;
  }
}

// OpenEXR reads a channel list by its content, not its declared size: in a
// 798-byte file (found by fuzz_exr) the list runs on past its size, so OpenEXR
// took later bytes for an opaque attribute of 1.75 GB and allocated it, while
// the walk by sizes saw nothing wrong. The list must end at its declared size.
// Likewise a box2i declaring 272 bytes (OpenEXR read 16 and took the rest for
// the next attributes: 1.68 GB allocated; fuzz_exr's second finding).
TEST_F(ImageIo, ExrAttributesMustEndAtTheirDeclaredSize) {
  for (const auto& [name, what] :
       {std::pair<const char*, const char*>{"exr/channel_list_shorter_than_its_size",
                                            "EXR channel list"},
        {"exr/box2i_longer_than_its_value", "EXR box2i attribute of 272 bytes"}}) {
    WriteFileAtomic(dir_ / "attr.exr", Regression(name));
    try {
      ReadDepthExr(dir_ / "attr.exr");
      ADD_FAILURE() << name << " read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("attr.exr: ") + what), std::string::npos)
          << e.what();
    }
  }
}

TEST(Preview, DepthColormapMapsNearAndFarToTheEndsAndMissesToBlack) {
  DepthImage depth(3, 1, 1, 0.0f);
  depth.at(0, 0) = 0.5f;
  depth.at(1, 0) = 1.5f;
  const Image<uint8_t> rgb = DepthPreview(depth);
  // Turbo: near end is dark blue-violet (blue > red), far end dark red (red > blue).
  EXPECT_GT(rgb.at(0, 0, 2), rgb.at(0, 0, 0));
  EXPECT_GT(rgb.at(1, 0, 0), rgb.at(1, 0, 2));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(rgb.at(2, 0, k), 0);
  DepthPreviewOptions bad;
  bad.z_min = 2.0f;
  bad.z_max = 1.0f;
  EXPECT_THROW(DepthPreview(depth, bad), InputError);
}

TEST(Preview, InstancesAreColouredOverGreyDepth) {
  DepthImage depth(6, 6, 1, 1.0f);
  LabelImage ids(6, 6, 1, 0);
  for (int v = 1; v < 5; ++v) {
    for (int u = 1; u < 5; ++u) ids.at(u, v) = u < 3 ? 1 : 2;
  }
  const Image<uint8_t> rgb = InstancePreview(depth, ids);
  // Background: grey (equal channels).
  EXPECT_EQ(rgb.at(0, 0, 0), rgb.at(0, 0, 1));
  EXPECT_EQ(rgb.at(0, 0, 1), rgb.at(0, 0, 2));
  // Ids 1 and 2 get different, non-grey colours; colours are stable per id.
  uint8_t c1[3], c2[3];
  IdColour(1, c1);
  IdColour(2, c2);
  EXPECT_NE(std::memcmp(c1, c2, 3), 0);
  EXPECT_FALSE(c1[0] == c1[1] && c1[1] == c1[2]);
  EXPECT_THROW(InstancePreview(depth, LabelImage(5, 6, 1, 0)), InputError);
}

}  // namespace
}  // namespace rbpsim::dataset
