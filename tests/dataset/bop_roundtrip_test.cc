#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/fs.h"
#include "core/rng.h"
#include "dataset/bop_models.h"
#include "dataset/bop_png.h"
#include "dataset/bop_reader.h"
#include "dataset/bop_writer.h"
#include "dataset/frame_pngs.h"
#include "dataset/nocs_writer.h"
#include "scene/synthesis.h"
#include "testing/float_values.h"

namespace rbpsim::dataset {
namespace {

using nlohmann::json;

scene::Suite SmallSuite() {
  return scene::ParseSuite(R"(
seed: 3
frames: 2
camera: {K: [295.5, 295.1, 161.3, 122.1], width: 320, height: 240}
objects: {count: [3, 4], triangles: 1200, categories: [mug, can, laptop, bottle]}
occluders: {probability: 0.5, visib_fract: [0.4, 0.7]}
sensor: {preset: kinect_v1}
segmentation: {miss_prob: 0.3, dilate_px: [-1, 2], jitter_px: 1}
sweep: {axes: {noise_level: [1, 2]}}
)",
                           "bop_test.yaml");
}

class BopRoundTrip : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / fmt::format("rbpsim_bop_test_{}", ::getpid());
    fs::remove_all(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

// Both layouts written with one FramePngs (as the render job does) hold the
// same files as each written alone: the shared depth and detector masks are
// the right object's, at each layout's own depth scale and level.
TEST_F(BopRoundTrip, SharedPngsWriteTheSameFiles) {
  const scene::Suite suite = SmallSuite();
  const scene::FrameSynthesizer synth(suite);
  BopWriterOptions bop_options;
  bop_options.depth_scale = 0.1;  // not NOCS's 1 mm: the two depth PNGs differ
  NocsWriterOptions nocs_options;
  nocs_options.png_level = 6;  // not BOP's 1: the two pred masks differ
  const BopWriter alone_bop(root_ / "alone/bop", suite.camera, bop_options);
  const NocsWriter alone_nocs(root_ / "alone/nocs", nocs_options);
  const BopWriter shared_bop(root_ / "shared/bop", suite.camera, bop_options);
  const NocsWriter shared_nocs(root_ / "shared/nocs", nocs_options);
  int pred_masks = 0;
  for (int k : {0, 1, 2, 3}) {
    const scene::Observation obs = synth.Synthesize(k);
    alone_bop.WriteFrame(obs, 0, k);
    alone_nocs.WriteFrame(obs, 0, k);
    FramePngs pngs(obs);
    shared_bop.WriteFrame(obs, 0, k, &pngs);
    shared_nocs.WriteFrame(obs, 0, k, &pngs);
    for (const scene::DetectedMask& m : obs.masks) pred_masks += m.detected;
  }
  EXPECT_GT(pred_masks, 4);
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root_ / "alone")) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), root_ / "alone");
    ASSERT_TRUE(fs::exists(root_ / "shared" / rel)) << rel;
    EXPECT_EQ(ReadFile(entry.path()), ReadFile(root_ / "shared" / rel)) << rel;
    ++files;
  }
  EXPECT_GT(files, 40);
}

TEST_F(BopRoundTrip, EveryFieldAndPixelComesBack) {
  const scene::Suite suite = SmallSuite();
  const scene::FrameSynthesizer synth(suite);
  BopWriter writer(root_, suite.camera);
  writer.WriteCamera();
  std::vector<scene::Observation> frames;
  for (int k : {2, 3}) {  // cell 1 (noise_level 2), images 0 and 1
    frames.push_back(synth.Synthesize(k));
    EXPECT_FALSE(writer.FrameDone(1, k - 2));
    writer.WriteFrame(frames.back(), 1, k - 2);
    EXPECT_TRUE(writer.FrameDone(1, k - 2));
  }
  EXPECT_FALSE(writer.FinalizeScene(1, 3));  // frame 2 missing: no merge
  ASSERT_TRUE(writer.FinalizeScene(1, 2));
  ASSERT_TRUE(writer.FinalizeModels({{1, 2}}));

  const json camera = json::parse(ReadFile(root_ / "camera.json"));
  EXPECT_EQ(camera.at("fx").get<double>(), 295.5);
  EXPECT_EQ(camera.at("cy").get<double>(), 122.1);
  EXPECT_EQ(camera.at("width").get<int>(), 320);
  EXPECT_EQ(camera.at("depth_scale").get<double>(), 1.0);

  const BopReader reader(root_);
  ASSERT_EQ(reader.Images().size(), 2u);
  const json info = json::parse(ReadFile(root_ / "test/000001/scene_gt_info.json"));
  const json models = json::parse(ReadFile(root_ / "models/models_info.json"));
  int missed = 0;
  for (int im = 0; im < 2; ++im) {
    const scene::Observation& obs = frames[im];
    EXPECT_EQ(reader.Images()[im], std::make_pair(std::string("000001"), im));
    const DatasetFrame f = reader.Read("000001", im);
    EXPECT_EQ(f.frame, obs.frame);
    EXPECT_EQ(f.camera.fx, obs.camera.fx);
    EXPECT_EQ(f.camera.cy, obs.camera.cy);
    EXPECT_EQ(f.camera.width, obs.camera.width);
    // Depth: exactly the mm the writer rounded to (the sensor already quantized).
    EXPECT_EQ(DepthToU16(f.depth, 1.0).data, DepthToU16(obs.depth, 1.0).data);
    for (size_t p = 0; p < f.depth.data.size(); ++p)
      ASSERT_NEAR(f.depth.data[p], obs.depth.data[p], 5e-4);
    ASSERT_EQ(f.objects.size(), obs.objects.size());
    for (size_t i = 0; i < obs.objects.size(); ++i) {
      const scene::ObjectTruth& t = obs.objects[i];
      const DatasetObject& o = f.objects[i];
      EXPECT_EQ(o.instance_id, t.instance_id);
      EXPECT_EQ(o.obj_id, BopObjId(obs.frame, t.instance_id));
      ASSERT_TRUE(o.category.has_value());
      EXPECT_EQ(*o.category, t.category);
      ASSERT_TRUE(o.gt.has_value());
      EXPECT_LT((o.gt->camera_from_object.R - t.box.camera_from_object.R).norm(), 1e-12);
      EXPECT_LT((o.gt->camera_from_object.t - t.box.camera_from_object.t).norm(), 1e-12);
      EXPECT_EQ(o.gt->size, t.box.size);
      EXPECT_EQ(o.scale, t.scale);
      EXPECT_EQ(o.handle_visible, t.handle_visible);
      EXPECT_EQ(o.visib_fract, t.stats.visib_fract);
      EXPECT_EQ(o.factors, obs.cell.factors);
      EXPECT_EQ(o.factors.at("noise_level"), "2");
      for (size_t p = 0; p < o.mask_visib.data.size(); ++p)
        ASSERT_EQ(o.mask_visib.data[p], obs.render.instance_ids.data[p] == t.instance_id);
      if (obs.masks[i].detected) {
        EXPECT_EQ(o.mask_pred.data, obs.masks[i].mask.data);
      } else {
        EXPECT_TRUE(o.mask_pred.empty());
        ++missed;
      }
      const json& gi = info.at(std::to_string(im)).at(i);
      EXPECT_EQ(gi.at("px_count_all").get<int64_t>(), t.stats.px_count_all);
      EXPECT_EQ(gi.at("px_count_visib").get<int64_t>(), t.stats.px_count_visib);
      EXPECT_EQ(gi.at("px_count_valid").get<int64_t>(), t.px_count_valid);
      EXPECT_LE(t.px_count_valid, t.stats.px_count_visib);
      EXPECT_EQ(gi.at("bbox_visib")[2].get<int>(), t.stats.bbox_visib.w);
      EXPECT_EQ(gi.at("bbox_obj")[0].get<int>(), t.stats.bbox_obj.x);
      // Amodal mask in the image.
      const std::string name = fmt::format("{:06d}_{:06d}.png", im, i);
      const Image<uint8_t> amodal = DecodePng8(ReadFile(root_ / "test/000001/mask" / name), name);
      int64_t amodal_in_image = 0;
      for (uint8_t m : amodal.data) amodal_in_image += m == 255;
      EXPECT_LE(amodal_in_image, t.stats.px_count_all);
      EXPECT_GE(amodal_in_image, t.stats.px_count_visib);
      // The model: PLY in mm, models_info extents and symmetries.
      const int obj_id = BopObjId(obs.frame, t.instance_id);
      const fs::path ply = root_ / "models" / fmt::format("obj_{:06d}.ply", obj_id);
      const TriangleMesh mesh = DecodePly(ReadFile(ply), ply.string());
      const TriangleMesh& src = obs.scene.objects[i].shape.mesh;
      ASSERT_EQ(mesh.NumVertices(), src.NumVertices());
      ASSERT_EQ(mesh.faces, src.faces);
      for (size_t v = 0; v < src.NumVertices(); v += 97)
        EXPECT_NEAR((mesh.vertices[v] - src.vertices[v] * t.scale * 1000).norm(), 0, 1e-3);
      const json& mi = models.at(std::to_string(obj_id));
      EXPECT_NEAR(mi.at("size_y").get<double>(), t.box.size.y() * 1000, 1e-2);
      EXPECT_GE(mi.at("diameter").get<double>(), t.box.size.norm() * 1000 * 0.8);
      EXPECT_EQ(mi.contains("symmetries_continuous"), IsYSymmetric(t.category));
      EXPECT_EQ(mi.contains("symmetries_discrete"), t.category == Category::kCan);
    }
  }
  EXPECT_GT(missed, 0) << "the seed must exercise missed detections";
  // Detected masks become ObjectSamples; missed ones do not.
  const DatasetFrame f0 = reader.Read("000001", 0);
  const auto samples = ToObjectSamples(f0, /*use_pred_masks=*/true);
  int detected = 0;
  for (const auto& m : frames[0].masks) detected += m.detected;
  EXPECT_LE(static_cast<int>(samples.size()), detected);
}

TEST_F(BopRoundTrip, DepthIsClippedNotWrapped) {
  DepthImage d(3, 1);
  d.data = {70.0f, 65.535f, 0.0004f};
  const Image<uint16_t> u = DepthToU16(d, 1.0);
  EXPECT_EQ(u.data[0], 65535);
  EXPECT_EQ(u.data[1], 65535);
  EXPECT_EQ(u.data[2], 0);
  EXPECT_EQ(DepthToU16(d, 0.1).data[1], 65535);
}

TEST_F(BopRoundTrip, MissingOrBrokenFilesAreInputErrors) {
  EXPECT_THROW(BopReader(root_ / "nothing"), InputError);
  fs::create_directories(root_ / "test/000000");
  WriteFileAtomic(root_ / "test/000000/scene_gt.json", "{\"0\": [");
  EXPECT_THROW(BopReader{root_}, InputError);
  EXPECT_THROW(DecodePly("ply\nformat ascii 1.0\n", "x.ply"), InputError);
  EXPECT_THROW(DecodePng8("not a png", "x.png"), InputError);
}

// Hostile files, written over one good frame: every one is an InputError that
// names the file, never a read past a buffer (ToObjectSamples loops over the
// camera's pixels and indexes the depth and every mask with them).
class BopHostile : public BopRoundTrip {
 protected:
  void SetUp() override {
    BopRoundTrip::SetUp();
    const scene::Suite suite = SmallSuite();
    const scene::FrameSynthesizer synth(suite);
    BopWriter writer(root_, suite.camera);
    writer.WriteCamera();
    writer.WriteFrame(synth.Synthesize(0), 0, 0);
    ASSERT_TRUE(writer.FinalizeScene(0, 1));
    ASSERT_TRUE(writer.FinalizeModels({{0, 1}}));
    dir_ = root_ / "test/000000";
    ASSERT_NO_THROW(BopReader(root_).Read("000000", 0));
  }
  json Load(const fs::path& path) const { return json::parse(ReadFile(path)); }
  void Save(const fs::path& path, const json& j) const { WriteFileAtomic(path, j.dump()); }
  // The message of the InputError that reading image 0 throws ("no error" if none).
  std::string ReadError() const {
    try {
      BopReader(root_).Read("000000", 0);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  }
  fs::path dir_;
};

TEST_F(BopHostile, MaskOfAnotherSizeThanTheCamera) {
  const fs::path mask = dir_ / "mask_visib/000000_000000.png";
  ASSERT_TRUE(fs::exists(mask));
  WriteFileAtomic(mask, EncodePng8(Image<uint8_t>(2, 2, 1, 255), 1));
  EXPECT_THAT(ReadError(), ::testing::AllOf(::testing::HasSubstr(mask.string()),
                                            ::testing::HasSubstr("image is 2x2")));
  WriteFileAtomic(mask, EncodePng8(Image<uint8_t>(320, 241, 1, 255), 1));  // one row too many
  EXPECT_THAT(ReadError(), ::testing::HasSubstr(mask.string()));
}

TEST_F(BopHostile, PredictedMaskOfAnotherSize) {
  fs::path pred;
  for (const auto& e : fs::directory_iterator(dir_ / "mask_pred")) pred = e.path();
  ASSERT_FALSE(pred.empty());
  WriteFileAtomic(pred, EncodePng8(Image<uint8_t>(640, 480, 1, 255), 1));
  EXPECT_THAT(ReadError(), ::testing::HasSubstr(pred.string()));
}

TEST_F(BopHostile, DepthOfAnotherSizeOrWithThreeChannels) {
  const fs::path depth = dir_ / "depth/000000.png";
  WriteFileAtomic(depth, EncodePng16(Image<uint16_t>(320, 240, 3, 500), 1));
  EXPECT_THAT(ReadError(), ::testing::AllOf(::testing::HasSubstr(depth.string()),
                                            ::testing::HasSubstr("channel")));
  // camera.json says 4000 wide: the depth (and every mask) disagree.
  WriteFileAtomic(depth, EncodePng16(Image<uint16_t>(320, 240, 1, 500), 1));
  json camera = Load(root_ / "camera.json");
  camera["width"] = 4000;
  Save(root_ / "camera.json", camera);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr(depth.string()));
  camera["width"] = -320;
  Save(root_ / "camera.json", camera);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("image size must be positive"));
}

// nlohmann's get<int>() of 1e33 is undefined behaviour (UBSan, found by
// fuzz_bop in camera.json's width); 2^32 wrapped to 0; 640.0 is no image width.
TEST_F(BopHostile, WholeNumbersThatAreNotInts) {
  const json camera = Load(root_ / "camera.json");
  for (const json& width : {json(1e33), json(4294967296ULL), json(320.0), json("320")}) {
    json bad = camera;
    bad["width"] = width;
    Save(root_ / "camera.json", bad);
    EXPECT_THAT(ReadError(), ::testing::HasSubstr((root_ / "camera.json").string() +
                                                  ": width: must be an integer"))
        << width.dump();
  }
  Save(root_ / "camera.json", camera);
  const fs::path gt_path = dir_ / "scene_gt.json", extras_path = dir_ / "scene_gt_rbpsim.json";
  json gt = Load(gt_path);
  gt["0"][0]["obj_id"] = 1.5e20;
  Save(gt_path, gt);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("object 0 obj_id: must be an integer"));
}

TEST_F(BopHostile, ArraysOfTheWrongLength) {
  const fs::path gt_path = dir_ / "scene_gt.json", cam_path = dir_ / "scene_camera.json";
  const json gt = Load(gt_path), cam = Load(cam_path);
  json bad = cam;
  bad["0"]["cam_K"].erase(8);
  Save(cam_path, bad);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("cam_K: expected 9 numbers"));
  Save(cam_path, cam);
  for (const char* key : {"cam_R_m2c", "cam_t_m2c"}) {
    bad = gt;
    bad["0"][0][key].erase(0);
    Save(gt_path, bad);
    EXPECT_THAT(ReadError(), ::testing::HasSubstr(key));
  }
  bad = gt;
  bad["0"][0]["cam_t_m2c"][1] = "far";
  Save(gt_path, bad);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("finite numbers"));
  bad = gt;
  bad["0"] = {{"obj_id", 1}};  // an object, not a list
  Save(gt_path, bad);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("not a list"));
  const fs::path extras_path = dir_ / "scene_gt_rbpsim.json";
  const json extras = Load(extras_path);
  bad = extras;
  bad["0"][0]["size"] = {0.1, 0.2};
  Save(extras_path, bad);
  Save(gt_path, gt);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("scene_gt_rbpsim.json: image 0 object 0 size"));
}

TEST_F(BopHostile, IdsAndSizesOutOfRange) {
  const fs::path gt_path = dir_ / "scene_gt.json", extras_path = dir_ / "scene_gt_rbpsim.json";
  const fs::path models_path = root_ / "models/models_info.json";
  const json gt = Load(gt_path), extras = Load(extras_path), models = Load(models_path);
  json bad = extras;
  bad["0"][0]["category_id"] = 6;
  Save(extras_path, bad);
  EXPECT_THAT(ReadError(), ::testing::AllOf(::testing::HasSubstr(extras_path.string()),
                                            ::testing::HasSubstr("category id 6 out of range")));
  bad["0"][0]["category_id"] = 0;
  bad["0"][0]["size"] = {0.1, -0.2, 0.1};
  Save(extras_path, bad);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("three positive numbers"));
  Save(extras_path, extras);
  bad = gt;
  bad["0"][0]["obj_id"] = 0;
  Save(gt_path, bad);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("obj_id 0"));
  Save(gt_path, gt);
  bad = models;
  bad[std::to_string(gt["0"][0]["obj_id"].get<int>())]["size_y"] = -5.0;
  Save(models_path, bad);
  EXPECT_THAT(ReadError(), ::testing::AllOf(::testing::HasSubstr(models_path.string()),
                                            ::testing::HasSubstr("three positive numbers")));
  bad = models;
  bad[std::to_string(gt["0"][0]["obj_id"].get<int>())]["category"] = "teapot";
  Save(models_path, bad);
  EXPECT_THAT(ReadError(), ::testing::AllOf(::testing::HasSubstr(models_path.string()),
                                            ::testing::HasSubstr("teapot")));
  Save(models_path, models);
  json info = Load(dir_ / "scene_camera.json");
  info["0"]["depth_scale"] = 0.0;
  Save(dir_ / "scene_camera.json", info);
  EXPECT_THAT(ReadError(), ::testing::HasSubstr("depth_scale must be positive"));
}

TEST_F(BopHostile, ImageIdsThatAreNotIntegers) {
  for (const char* key : {"zero", "1x", "-1", "99999999999", ""}) {
    SCOPED_TRACE(key);
    WriteFileAtomic(dir_ / "scene_gt.json", json{{key, json::array()}}.dump());
    try {
      BopReader reader(root_);
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("scene_gt.json: image id"));
    }
  }
}

}  // namespace
}  // namespace rbpsim::dataset

namespace rbpsim::dataset {
namespace {

// The hand-made greyscale PNG decodes (through libpng) to the same pixels at every level.
TEST(BopPng, GreyMasksRoundTripAtEveryLevel) {
  Image<uint8_t> mask(37, 23, 1, 0);
  for (size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = (i % 7 < 3) ? 255 : (i % 5) * 40;
  for (int level : {0, 1, 6, 9}) {
    const Image<uint8_t> back = DecodePng8(EncodePng8(mask, level), "mask.png");
    EXPECT_EQ(back.width, 37);
    EXPECT_EQ(back.height, 23);
    EXPECT_EQ(back.channels, 1);
    EXPECT_EQ(back.data, mask.data) << level;
  }
  Image<uint16_t> depth(5, 4, 1, 0);
  for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = static_cast<uint16_t>(i * 3001);
  EXPECT_EQ(DecodePng16(EncodePng16(depth, 1), "d.png").data, depth.data);
}

}  // namespace
}  // namespace rbpsim::dataset

namespace rbpsim::dataset {
namespace {

// Rows that repeat the row above are deflated as cached pieces joined into
// one stream (bop_png.cc); libpng inflates it, checking the Adler-32, to the
// same pixels whatever the run lengths (below, at and above the shortest run
// cached, powers of two and not), where the runs lie, the level and the kind.
TEST(BopPng, RepeatedRowsRoundTripWhateverTheRuns) {
  for (int run : {1, 7, 8, 9, 64, 255, 256, 257, 300}) {
    for (int level : {0, 1, 6, 9}) {
      const int h = run + 12;
      Image<uint8_t> mask(53, h, 1, 0);
      Image<uint8_t> colour(53, h, 3, 0);
      Image<uint16_t> depth(53, h, 1, 0);
      for (int v = 0; v < h; ++v) {
        const bool in_run = v >= 5 && v < 5 + run;  // rows 5 .. 4 + run repeat row 4
        for (int u = 0; u < 53; ++u) {
          const int seed = in_run ? 4 * 53 + u : v * 53 + u;
          mask.at(u, v) = static_cast<uint8_t>(seed % 3 == 0 ? 255 : seed % 11);
          for (int c = 0; c < 3; ++c) colour.at(u, v, c) = static_cast<uint8_t>(seed * (c + 3));
          depth.at(u, v) = static_cast<uint16_t>(700 + seed * 37 % 997);
        }
      }
      EXPECT_EQ(DecodePng8(EncodePng8(mask, level), "mask.png").data, mask.data) << run << level;
      EXPECT_EQ(DecodePng8(EncodePng8(colour, level), "coord.png").data, colour.data)
          << run << level;
      EXPECT_EQ(DecodePng16(EncodePng16(depth, level), "depth.png").data, depth.data)
          << run << level;
    }
  }
  // An image of one repeated row, and one that ends in a run.
  const Image<uint8_t> blank(640, 480, 1, 0);
  EXPECT_EQ(DecodePng8(EncodePng8(blank, 1), "blank.png").data, blank.data);
  Image<uint8_t> tail(31, 40, 1, 0);
  for (int u = 0; u < 31; ++u) tail.at(u, 0) = static_cast<uint8_t>(u * 8);
  EXPECT_EQ(DecodePng8(EncodePng8(tail, 1), "tail.png").data, tail.data);
}

// A 640x480 mask of a small object: the empty rows cost almost nothing.
TEST(BopPng, EmptyRowsOfAMaskAreSmall) {
  Image<uint8_t> mask(640, 480, 1, 0);
  for (int v = 200; v < 260; ++v)
    for (int u = 300; u < 350; ++u) mask.at(u, v) = 255;
  const std::string png = EncodePng8(mask, 1);
  EXPECT_EQ(DecodePng8(png, "mask.png").data, mask.data);
  EXPECT_LT(png.size(), 1500u);
}

// The SSE2 conversion equals the scalar rule (round half away from zero,
// clipped to [0, 65535], NaN and non-positive to 0) on hostile values and on
// a sweep of float bit patterns, at both scales the writers use.
TEST(BopPng, DepthToU16MatchesTheScalarRule) {
  auto scalar = [](float z, double scale) -> uint16_t {
    const double x = std::min(z * 1000.0 / scale, 65535.0);
    if (!(x > 0)) return 0;
    return static_cast<uint16_t>(std::lround(x));
  };
  std::vector<float> values = {0.0f,
                               -0.0f,
                               -1.0f,
                               0.0005f,
                               0.0015f,
                               0.0025f,
                               1.2345f,
                               65.535f,
                               65.5355f,
                               70.0f,
                               std::numeric_limits<float>::infinity(),
                               -std::numeric_limits<float>::infinity(),
                               std::numeric_limits<float>::quiet_NaN(),
                               std::numeric_limits<float>::denorm_min()};
  testing::AppendFloatBitPatterns(65521, &values);
  for (double scale : {1.0, 0.1}) {
    DepthImage depth(static_cast<int>(values.size()), 1, 1, 0.0f);
    depth.data = values;
    const Image<uint16_t> out = DepthToU16(depth, scale);
    size_t wrong = 0;
    for (size_t i = 0; i < values.size(); ++i) wrong += out.data[i] != scalar(values[i], scale);
    EXPECT_EQ(wrong, 0u) << scale;
  }
}

}  // namespace
}  // namespace rbpsim::dataset

namespace rbpsim::dataset {
namespace {

// models_info's diameter is the largest distance between the mesh's vertices
// (all of them below 400), equal bit for bit to the plain Eigen double loop.
TEST(BopModels, DiameterIsTheLargestVertexDistance) {
  Rng rng(17);
  for (int n : {2, 3, 5, 8, 123, 399}) {
    TriangleMesh mesh;
    for (int i = 0; i < n; ++i) {
      mesh.vertices.emplace_back(static_cast<float>(rng.Uniform(-0.1, 0.3)),
                                 static_cast<float>(rng.Uniform(-0.2, 0.1)),
                                 static_cast<float>(rng.Uniform(-0.05, 0.05)));
    }
    mesh.faces.emplace_back(0, 1, n - 1);
    float d2 = 0;
    for (const Vec3f& a : mesh.vertices)
      for (const Vec3f& b : mesh.vertices) d2 = std::max(d2, (a - b).squaredNorm());
    const nlohmann::json info = ModelInfo(mesh, Category::kMug);
    EXPECT_EQ(info.at("diameter").get<double>(), std::sqrt(static_cast<double>(d2))) << n;
  }
}

}  // namespace
}  // namespace rbpsim::dataset
