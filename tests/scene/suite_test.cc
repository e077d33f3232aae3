#include "scene/suite.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "core/error.h"

namespace rbpsim::scene {
namespace {

using ::testing::HasSubstr;

std::string Data(const std::string& name) {
  return std::string(RBPSIM_SOURCE_DIR) + "/tests/scene/data/" + name;
}

std::string ErrorOf(const std::string& path) {
  try {
    LoadSuite(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string ErrorOfText(const std::string& text) {
  try {
    ParseSuite(text, "inline.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SuiteParse, ShippedSuitesLoad) {
  for (const char* name : {"smoke", "ci", "robustness", "train"}) {
    const Suite s = LoadSuite(std::string(RBPSIM_SOURCE_DIR) + "/scenes/" + name + ".yaml");
    EXPECT_EQ(s.name, name);
    EXPECT_GT(s.NumFrames(), 0);
    EXPECT_EQ(s.camera.fx, 591.0125);
    EXPECT_EQ(s.sensor.model.size(), 8u) << name;  // kinect_v1 chain
  }
  const Suite smoke = LoadSuite(std::string(RBPSIM_SOURCE_DIR) + "/scenes/smoke.yaml");
  EXPECT_EQ(smoke.frames, 4);
  EXPECT_EQ(smoke.objects.count.lo, 3);
  EXPECT_EQ(smoke.objects.count.hi, 5);
  EXPECT_EQ(smoke.objects.categories.size(), 6u);
  EXPECT_EQ(smoke.objects.deformation.mode, DeformMode::kNonLinear);
  EXPECT_DOUBLE_EQ(smoke.occluders.probability, 0.5);
  EXPECT_DOUBLE_EQ(smoke.segmentation.options.dilate_max_px, 2.0);
}

TEST(SuiteParse, ErrorsNameFileLineColumnAndKey) {
  EXPECT_THAT(ErrorOf(Data("bad_unknown_key.yaml")),
              HasSubstr("bad_unknown_key.yaml:4:3: camera_pose.radus: unknown key \"radus\""));
  EXPECT_THAT(ErrorOf(Data("bad_wrong_type.yaml")),
              HasSubstr("bad_wrong_type.yaml:2:9: frames: expected an integer, got \"many\""));
  EXPECT_THAT(
      ErrorOf(Data("bad_range_reversed.yaml")),
      HasSubstr("bad_range_reversed.yaml:3:18: camera_pose.elevation_deg: range is reversed"));
  EXPECT_THAT(
      ErrorOf(Data("bad_missing_mesh.yaml")),
      HasSubstr("bad_missing_mesh.yaml:5:13: objects.meshes[0].file: mesh file not found:"));
  EXPECT_THAT(
      ErrorOf(Data("bad_out_of_range.yaml")),
      HasSubstr("bad_out_of_range.yaml:3:14: segmentation.miss_prob: 1.5 is out of range [0, 1]"));
  EXPECT_THAT(
      ErrorOf(Data("bad_stage_type.yaml")),
      HasSubstr(
          "bad_stage_type.yaml:5:13: sensor.stages[1].type: unknown value \"salt_and_pepper\""));
  EXPECT_THAT(ErrorOf(Data("no_such_file.yaml")), HasSubstr("no_such_file.yaml"));
}

TEST(SuiteParse, MoreBadInput) {
  EXPECT_THAT(ErrorOfText("frames: [1, 2"), HasSubstr("inline.yaml:1:"));  // syntax
  EXPECT_THAT(ErrorOfText("- 1\n- 2\n"), HasSubstr("must be a YAML map"));
  EXPECT_THAT(ErrorOfText("camera: {preset: kinect}"), HasSubstr("camera.preset: unknown value"));
  EXPECT_THAT(ErrorOfText("camera: {K: [1, 2]}"), HasSubstr("camera.K: expected a list of 4 to 9"));
  EXPECT_THAT(ErrorOfText("objects: {categories: [mug, teapot]}"),
              HasSubstr("inline.yaml:1:29: objects.categories: unknown category \"teapot\""));
  EXPECT_THAT(ErrorOfText("objects: {count: [3, 40]}"),
              HasSubstr("objects.count: range [3, 40] must lie"));
  EXPECT_THAT(ErrorOfText("sweep: {axes: {noise: [1]}}"),
              HasSubstr("sweep.axes.noise: unknown key"));
  EXPECT_THAT(ErrorOfText("sweep: {axes: {occlusion: [[0.8, 0.2]]}}"),
              HasSubstr("sweep.axes.occlusion: range is reversed"));
  EXPECT_THAT(ErrorOfText("sensor: {preset: kinect_v1, stages: []}"), HasSubstr("not both"));
  EXPECT_THAT(ErrorOfText("sensor: {stages: [{type: gaussian, sigma: -1}]}"),
              HasSubstr("sensor.stages[0].sigma: -1 is out of range"));
  EXPECT_THAT(ErrorOfText("table: {background: maybe}"),
              HasSubstr("table.background: expected true or false"));
  EXPECT_THAT(ErrorOfText("segmentation: {dilate_px: [3, 1]}"), HasSubstr("range is reversed"));
}

TEST(SuiteParse, CameraFromKAndStages) {
  const Suite s = ParseSuite(R"(
camera: {K: [500, 0, 100, 0, 510, 80, 0, 0, 1], width: 200, height: 160}
sensor:
  level: 0.5
  stages:
    - {type: gaussian, sigma: 0.001}
    - {type: range_clip, range: [0.3, 2.0]}
    - {type: quantize}
)",
                             "x.yaml");
  EXPECT_EQ(s.camera.fx, 500);
  EXPECT_EQ(s.camera.fy, 510);
  EXPECT_EQ(s.camera.cx, 100);
  EXPECT_EQ(s.camera.cy, 80);
  EXPECT_EQ(s.camera.width, 200);
  EXPECT_EQ(s.sensor.model.Describe(), "gaussian+range_clip+quantize");
  EXPECT_EQ(s.sensor.level, 0.5);
  EXPECT_EQ(s.name, "x");
}

TEST(SuiteParse, MeshSourcesResolveAgainstTheSuiteFolder) {
  const Suite s = LoadSuite(Data("good_meshes.yaml"));
  ASSERT_EQ(s.objects.meshes.size(), 1u);
  EXPECT_EQ(s.objects.meshes[0].category, Category::kMug);
  EXPECT_THAT(s.objects.meshes[0].path, HasSubstr("tests/scene/data/meshes/tetra.obj"));
}

TEST(Sweep, GridYieldsEveryCellWithFactors) {
  const Suite s = ParseSuite(R"(
frames: 3
occluders: {probability: 0.2}
sweep:
  axes:
    mask_error: [0, 2]
    noise_level: [0, 0.5, 1]
    occlusion: [none, [0.2, 0.4]]
)",
                             "g.yaml");
  ASSERT_EQ(s.NumCells(), 12);
  EXPECT_EQ(s.NumFrames(), 36);
  const std::vector<CellSpec> cells = s.Cells();
  // Fixed axis order (noise_level, occlusion, ..., mask_error), last fastest.
  EXPECT_EQ(cells[0].factors.at("noise_level"), "0");
  EXPECT_EQ(cells[0].factors.at("occlusion"), "none");
  EXPECT_EQ(cells[0].factors.at("mask_error"), "0");
  EXPECT_EQ(cells[1].factors.at("mask_error"), "2");
  EXPECT_DOUBLE_EQ(cells[1].mask_level, 2.0);
  EXPECT_EQ(cells[2].factors.at("occlusion"), "0.2:0.4");
  EXPECT_DOUBLE_EQ(cells[2].occluders.probability, 1.0);
  EXPECT_DOUBLE_EQ(cells[2].occluders.visib_fract.lo, 0.2);
  EXPECT_DOUBLE_EQ(cells[0].occluders.probability, 0.0);
  EXPECT_EQ(cells[11].factors.at("noise_level"), "1");
  EXPECT_DOUBLE_EQ(cells[4].noise_level, 0.5);
  std::set<std::map<std::string, std::string>> distinct;
  for (const auto& c : cells) distinct.insert(c.factors);
  EXPECT_EQ(distinct.size(), 12u);
  EXPECT_EQ(s.CellOfFrame(5).index, 1);
  EXPECT_EQ(s.CellOfFrame(35).index, 11);
}

TEST(Sweep, EachVariesOneAxisAtATime) {
  const Suite s = ParseSuite(R"(
frames: 2
objects: {family: train}
sweep:
  mode: each
  axes:
    family: [train, heldout]
    deform_strength: [0, 2.5]
    lid_angle_deg: [[30, 60]]
)",
                             "e.yaml");
  ASSERT_EQ(s.NumCells(), 5);
  const auto cells = s.Cells();
  EXPECT_EQ(cells[1].factors.at("axis"), "family");
  EXPECT_EQ(cells[1].family, "heldout");
  EXPECT_EQ(cells[1].factors.count("deform_strength"), 0u);
  EXPECT_EQ(cells[3].factors.at("deform_strength"), "2.5");
  EXPECT_EQ(cells[3].deformation.mode, DeformMode::kNonLinear);
  EXPECT_EQ(cells[3].family, "train");
  EXPECT_TRUE(cells[4].deformation.has_lid_angle);
  EXPECT_DOUBLE_EQ(cells[4].deformation.lid_angle_deg.hi, 60);
  EXPECT_FALSE(cells[0].deformation.has_lid_angle);
}

// A grid of 4 axes with n values each has n^4 cells. In 32-bit arithmetic
// 257^4 = 4,362,470,401 wraps to 67,503,105 (under the 1e8-frame limit) and
// 256^4 = 2^32 wraps to 0: the limit must see the true count.
std::string GridOf(int values_per_axis, int frames) {
  std::string zeros = "[0", nones = "[none";
  for (int i = 1; i < values_per_axis; ++i) {
    zeros += ", 0";
    nones += ", none";
  }
  zeros += "]";
  nones += "]";
  return "frames: " + std::to_string(frames) + "\nsweep:\n  axes:\n    noise_level: " + zeros +
         "\n    mask_error: " + zeros + "\n    deform_strength: " + zeros +
         "\n    occlusion: " + nones + "\n";
}

TEST(Sweep, GridsPastTheFrameLimitAreRejectedWithoutOverflow) {
  for (int n : {257, 256, 1000}) {
    SCOPED_TRACE(n);
    EXPECT_THAT(ErrorOfText(GridOf(n, 1)),
                HasSubstr("sweep cells is more than the limit of 100000000 frames"));
  }
  EXPECT_EQ(ErrorOfText(GridOf(100, 1)), "no error");  // 100^4 = 1e8 cells: at the limit
  EXPECT_THAT(ErrorOfText(GridOf(100, 2)),
              HasSubstr("2 frames per cell x 100000000 sweep cells is more than the limit"));
  EXPECT_EQ(ErrorOfText(GridOf(10, 10000)), "no error");  // 10^4 cells x 10^4 = 1e8 frames
  EXPECT_THAT(ErrorOfText(GridOf(10, 10001)),
              HasSubstr("10001 frames per cell x 10000 sweep cells is more than the limit"));
  const Suite s = ParseSuite(GridOf(10, 10000), "grid.yaml");
  EXPECT_EQ(s.NumCells(), 10000);
  EXPECT_EQ(s.NumFrames(), 100000000);
  // One cell is built alone, equal to the same entry of the whole list.
  const CellSpec last = s.CellOfFrame(s.NumFrames() - 1);
  EXPECT_EQ(last.index, 9999);
  EXPECT_EQ(last.factors, s.Cells().back().factors);
}

TEST(Sweep, RobustnessSuiteCoversEveryAxis) {
  const Suite s = LoadSuite(std::string(RBPSIM_SOURCE_DIR) + "/scenes/robustness.yaml");
  EXPECT_EQ(s.sweep_mode, SweepMode::kEach);
  EXPECT_EQ(s.axes.size(), 6u);
  EXPECT_EQ(s.NumCells(), 5 + 5 + 2 + 4 + 3 + 4);
}

}  // namespace
}  // namespace rbpsim::scene
