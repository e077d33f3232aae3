#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "core/fs.h"
#include "dataset/bop_png.h"
#include "dataset/image_io.h"
#include "dataset/nocs_reader.h"
#include "dataset/nocs_writer.h"
#include "scene/synthesis.h"
#include "testing/float_values.h"

namespace rbpsim::dataset {
namespace {

using nlohmann::json;

class NocsRoundTrip : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / fmt::format("rbpsim_nocs_test_{}", ::getpid());
    fs::remove_all(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

TEST_F(NocsRoundTrip, EveryFieldAndPixelComesBack) {
  const scene::Suite suite = scene::ParseSuite(R"(
seed: 9
frames: 2
camera: {K: [295.5, 295.1, 161.3, 122.1], width: 320, height: 240}
objects: {count: [3, 5], triangles: 1200}
sensor: {preset: kinect_v1}
segmentation: {miss_prob: 0.3, dilate_px: [0, 2]}
)",
                                               "nocs_test.yaml");
  const scene::FrameSynthesizer synth(suite);
  NocsWriterOptions options;
  options.write_exr = true;
  const NocsWriter writer(root_, options);
  std::vector<scene::Observation> frames;
  for (int k = 0; k < 2; ++k) {
    frames.push_back(synth.Synthesize(k));
    EXPECT_FALSE(writer.FrameDone(0, k));
    writer.WriteFrame(frames.back(), 0, k);
    EXPECT_TRUE(writer.FrameDone(0, k));
  }
  NocsReaderOptions ro;
  ro.load_coord = true;
  const NocsReader reader(root_, ro);
  ASSERT_EQ(reader.Images().size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const scene::Observation& obs = frames[k];
    const NocsFrame nf = reader.Read("00000", k);
    const DatasetFrame& f = nf.frame;
    EXPECT_EQ(f.frame, k);
    EXPECT_EQ(f.camera.fx, obs.camera.fx);
    EXPECT_EQ(f.camera.cx, obs.camera.cx);
    EXPECT_EQ(DepthToU16(f.depth, 1.0).data, DepthToU16(obs.depth, 1.0).data);
    // NOCS map: 8-bit quantization only, z flipped and flipped back.
    for (size_t p = 0; p < obs.render.instance_ids.data.size(); ++p) {
      for (int c = 0; c < 3; ++c) {
        const float expected =
            obs.render.instance_ids.data[p] ? obs.render.nocs.data[3 * p + c] : 0.0f;
        ASSERT_NEAR(nf.coord.data[3 * p + c], expected, 0.5 / 255 + 1e-6) << p << " " << c;
      }
    }
    ASSERT_EQ(f.objects.size(), obs.objects.size());
    for (size_t i = 0; i < obs.objects.size(); ++i) {
      const scene::ObjectTruth& t = obs.objects[i];
      const DatasetObject& o = f.objects[i];
      EXPECT_EQ(o.instance_id, t.instance_id);
      EXPECT_EQ(*o.category, t.category);
      ASSERT_TRUE(o.gt);
      EXPECT_LT((o.gt->camera_from_object.R - t.box.camera_from_object.R).norm(), 1e-12);
      EXPECT_EQ(o.gt->camera_from_object.t, t.box.camera_from_object.t);
      EXPECT_EQ(o.gt->size, t.box.size);
      EXPECT_EQ(o.handle_visible, t.handle_visible);
      EXPECT_EQ(o.visib_fract, t.stats.visib_fract);
      for (size_t p = 0; p < o.mask_visib.data.size(); ++p)
        ASSERT_EQ(o.mask_visib.data[p], obs.render.instance_ids.data[p] == t.instance_id);
      if (obs.masks[i].detected) {
        EXPECT_EQ(o.mask_pred.data, obs.masks[i].mask.data);
      } else {
        EXPECT_TRUE(o.mask_pred.empty());
      }
    }
    // Meta lines: "inst_id cls_id name" with 1-based classes.
    std::istringstream meta(ReadFile(writer.FrameStem(0, k).string() + "_meta.txt"));
    for (const scene::ObjectTruth& t : obs.objects) {
      int inst, cls;
      std::string name;
      meta >> inst >> cls >> name;
      EXPECT_EQ(inst, t.instance_id);
      EXPECT_EQ(cls, CategoryId(t.category) + 1);
      EXPECT_EQ(name, t.model_name);
    }
    // Mask PNG: 255 background, ids elsewhere.
    const std::string stem = writer.FrameStem(0, k).string();
    const Image<uint8_t> mask = DecodePng8(ReadFile(stem + "_mask.png"), "mask");
    for (size_t p = 0; p < mask.data.size(); ++p) {
      const uint16_t id = obs.render.instance_ids.data[p];
      ASSERT_EQ(mask.data[p], id ? id : 255);
    }
    // Full-precision EXR beside the PNGs.
    EXPECT_EQ(ReadDepthExr(stem + "_depth.exr").data, obs.depth.data);
    EXPECT_EQ(ReadNocsExr(stem + "_coord.exr").data, obs.render.nocs.data);
  }
}

// The NOCS loader: img = cv2.imread(coord)[:, :, :3][:, :, (2, 1, 0)] / 255;
// img[:, :, 2] = 1 - img[:, :, 2]. File channels are R, G, B.
TEST_F(NocsRoundTrip, CoordEncodingMatchesTheNocsLoader) {
  Image<float> nocs(2, 1, 3, 0.0f);
  nocs.data = {0.1f, 0.6f, 0.2f, 0.9f, 0.0f, 1.0f};
  LabelImage ids(2, 1, 1, 1);
  const Image<uint8_t> rgb = EncodeNocsCoord(nocs, ids);
  EXPECT_EQ(rgb.data[0], 26);   // round(0.1 * 255)
  EXPECT_EQ(rgb.data[1], 153);  // round(0.6 * 255)
  EXPECT_EQ(rgb.data[2], 204);  // round((1 - 0.2) * 255)
  EXPECT_EQ(rgb.data[5], 0);    // z = 1 -> 0
  const Image<uint8_t> decoded_png = DecodePng8(EncodePng8(rgb, 6), "coord");
  const Image<float> back = DecodeNocsCoord(decoded_png);
  EXPECT_NEAR(back.data[2], 0.2f, 0.5f / 255);
  EXPECT_NEAR(back.data[5], 1.0f, 1e-6);
}

// The coord encoding is std::lround(clamp(x, 0, 1) · 255) per channel (z
// flipped): on the half-way points between codes and their float neighbours,
// the ends, NaN and a sweep of float bit patterns; background pixels stay 0.
TEST_F(NocsRoundTrip, CoordEncodingRoundsAsLround) {
  std::vector<float> values = {0.0f,
                               -0.0f,
                               1.0f,
                               -1.0f,
                               2.0f,
                               std::numeric_limits<float>::quiet_NaN(),
                               std::numeric_limits<float>::infinity()};
  for (int k = 0; k < 256; ++k) {
    for (double centre : {k / 255.0, (k + 0.5) / 255.0})
      testing::AppendFloatNeighbours(centre, &values);
  }
  testing::AppendFloatBitPatterns(65521, &values);
  const int n = static_cast<int>(values.size());
  Image<float> nocs(n, 2, 3, 0.0f);
  LabelImage ids(n, 2, 1, 0);
  for (int u = 0; u < n; ++u) {
    for (int c = 0; c < 3; ++c) nocs.at(u, 0, c) = values[(u + 97 * c) % n];
    ids.at(u, 0) = 1;  // row 1 is background
  }
  const Image<uint8_t> rgb = EncodeNocsCoord(nocs, ids);
  auto lround255 = [](float x) {
    return static_cast<uint8_t>(std::lround(std::clamp(x, 0.0f, 1.0f) * 255));
  };
  int wrong = 0;
  for (int u = 0; u < n; ++u) {
    wrong += rgb.at(u, 0, 0) != lround255(nocs.at(u, 0, 0));
    wrong += rgb.at(u, 0, 1) != lround255(nocs.at(u, 0, 1));
    wrong += rgb.at(u, 0, 2) != lround255(1.0f - nocs.at(u, 0, 2));
    wrong += rgb.at(u, 1, 0) + rgb.at(u, 1, 1) + rgb.at(u, 1, 2) != 0;
  }
  EXPECT_EQ(wrong, 0);
}

// A CAMERA25-style frame another tool wrote: 3-channel depth (cv2 [1]*256 + [2]),
// 3-channel mask read through cv2 channel [2], 4-token meta with a distractor.
TEST_F(NocsRoundTrip, ReadsCameraStyleFrames) {
  const fs::path dir = root_ / "val" / "00007";
  fs::create_directories(dir);
  Image<uint8_t> depth(4, 2, 3, 0), mask(4, 2, 3, 255);
  const int mm[8] = {0, 500, 1000, 32001, 257, 65535 - 1, 700, 800};
  for (int p = 0; p < 8; ++p) {
    depth.data[3 * p + 1] = static_cast<uint8_t>(mm[p] / 256);  // G
    depth.data[3 * p + 0] = static_cast<uint8_t>(mm[p] % 256);  // R = cv2 index 2
  }
  mask.data[3 * 1 + 0] = 1;  // cv2 index [2] = R: instance 1 at pixel 1
  mask.data[3 * 2 + 0] = 2;
  WriteFileAtomic(dir / "0003_depth.png", EncodePng8(depth, 1));
  WriteFileAtomic(dir / "0003_mask.png", EncodePng8(mask, 1));
  WriteFileAtomic(dir / "0003_meta.txt", "1 6 03797390 abc\n2 0 00000000 distractor\n");
  NocsReaderOptions o;
  o.split = "val";
  o.camera = Camera::Camera25();
  // No _gt.json: the images must have the size of the options' camera.
  EXPECT_THROW(NocsReader(root_, o).Read("00007", 3), InputError);
  o.camera.width = 4;
  o.camera.height = 2;
  const NocsReader reader(root_, o);
  ASSERT_EQ(reader.Images().size(), 1u);
  const DatasetFrame f = reader.Read("00007", 3).frame;
  EXPECT_EQ(f.camera.fx, 577.5);
  EXPECT_FLOAT_EQ(f.depth.data[1], 0.5f);
  EXPECT_FLOAT_EQ(f.depth.data[2], 1.0f);
  EXPECT_EQ(f.depth.data[3], 0.0f);  // 32001 = no depth (SPD)
  EXPECT_FLOAT_EQ(f.depth.data[4], 0.257f);
  ASSERT_EQ(f.objects.size(), 1u);  // the distractor is skipped
  EXPECT_EQ(*f.objects[0].category, Category::kMug);
  EXPECT_EQ(f.objects[0].mask_visib.data[1], 1);
  EXPECT_EQ(f.objects[0].mask_visib.data[2], 0);
  EXPECT_FALSE(f.objects[0].gt.has_value());
  WriteFileAtomic(dir / "0004_meta.txt", "1 9 x\n");
  WriteFileAtomic(dir / "0004_depth.png", EncodePng8(depth, 1));
  WriteFileAtomic(dir / "0004_mask.png", EncodePng8(mask, 1));
  EXPECT_THROW(NocsReader(root_, o).Read("00007", 4), InputError);
}

// Hostile files over one good frame: each is an InputError naming the file,
// never a read past a buffer.
class NocsHostile : public NocsRoundTrip {
 protected:
  void SetUp() override {
    NocsRoundTrip::SetUp();
    const scene::Suite suite = scene::ParseSuite(R"(
seed: 4
frames: 1
camera: {K: [295.5, 295.1, 161.3, 122.1], width: 320, height: 240}
objects: {count: [3, 3], triangles: 800}
segmentation: {miss_prob: 0}
)",
                                                 "nocs_hostile.yaml");
    NocsWriter(root_, {}).WriteFrame(scene::FrameSynthesizer(suite).Synthesize(0), 0, 0);
    stem_ = (root_ / "test/00000/0000").string();
    options_.load_coord = true;
    ASSERT_NO_THROW(NocsReader(root_, options_).Read("00000", 0));
    gt_ = json::parse(ReadFile(stem_ + "_gt.json"));
  }
  std::string ReadError() const {
    try {
      NocsReader(root_, options_).Read("00000", 0);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  }
  void SaveGt(const json& gt) const { WriteFileAtomic(stem_ + "_gt.json", gt.dump()); }
  std::string stem_;
  NocsReaderOptions options_;
  json gt_;
};

TEST_F(NocsHostile, GtJsonSizeDisagreesWithTheImages) {
  json bad = gt_;
  bad["width"] = 4000;
  bad["height"] = 4000;
  SaveGt(bad);
  EXPECT_THAT(ReadError(),
              ::testing::AllOf(::testing::HasSubstr(stem_ + "_depth.png"),
                               ::testing::HasSubstr("the frame's camera is 4000x4000")));
  bad["width"] = 0;
  SaveGt(bad);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("image size must be positive"));
}

TEST_F(NocsHostile, ImagesOfAnotherSize) {
  for (const char* suffix : {"_mask.png", "_pred_1.png", "_coord.png"}) {
    SCOPED_TRACE(suffix);
    const std::string path = stem_ + suffix;
    ASSERT_TRUE(fs::exists(path));
    const std::string good = ReadFile(path);
    WriteFileAtomic(path, EncodePng8(Image<uint8_t>(2, 2, 1, 255), 1));
    EXPECT_THAT(ReadError(),
                ::testing::AllOf(::testing::HasSubstr(path), ::testing::HasSubstr("image is 2x2")));
    WriteFileAtomic(path, good);
  }
  // A grey coord map of the right size: the decoder needs 3 channels.
  WriteFileAtomic(stem_ + "_coord.png", EncodePng8(Image<uint8_t>(320, 240, 1, 7), 1));
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("expected 3 channel(s)"));
  // 16-bit depth with 3 channels (U16ToDepth would write 3x past its image).
  WriteFileAtomic(stem_ + "_depth.png", EncodePng16(Image<uint16_t>(320, 240, 3, 9), 1));
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("_depth.png: expected 1 channel(s)"));
}

TEST_F(NocsHostile, ArraysOfTheWrongLengthAndBadSizes) {
  json bad = gt_;
  bad["K"] = {577.5, 0.0, 319.5};
  SaveGt(bad);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("_gt.json: K: expected 9 numbers"));
  const int inst = gt_["objects"][0]["inst_id"];
  for (const char* key : {"rotation", "translation", "size"}) {
    SCOPED_TRACE(key);
    bad = gt_;
    bad["objects"][0][key].erase(0);
    SaveGt(bad);
    EXPECT_THAT(ReadError(), ::testing::HasSubstr(fmt::format("inst_id {} {}", inst, key)));
  }
  bad = gt_;
  bad["objects"][0]["size"][2] = -0.1;
  SaveGt(bad);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("three positive numbers"));
  bad = gt_;
  bad["objects"] = 3;
  SaveGt(bad);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("objects: expected a list"));
}

TEST_F(NocsHostile, MetaIdsAndFileNames) {
  const std::string meta = ReadFile(stem_ + "_meta.txt");
  for (const char* line :
       {"1x 1 m\n", "255 1 m\n", "0 1 m\n", "1 -1 m\n", "1 7 m\n", "99999999999 1 m\n"}) {
    SCOPED_TRACE(line);
    WriteFileAtomic(stem_ + "_meta.txt", line);
    EXPECT_THAT(ReadError(), ::testing::HasSubstr("_meta.txt:1: "));
  }
  WriteFileAtomic(stem_ + "_meta.txt", meta);
  WriteFileAtomic(root_ / "test/00000/abcd_meta.txt", meta);
  try {
    NocsReader reader(root_, options_);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("abcd_meta.txt: expected NNNN_meta.txt"));
  }
}

}  // namespace
}  // namespace rbpsim::dataset
