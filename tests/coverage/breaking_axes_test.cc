#include "coverage/breaking_axes.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "coverage/accuracy.h"
#include "scene/sampler.h"

namespace rbpsim::coverage {
namespace {

const scene::Suite& Train() {
  static const scene::Suite s = scene::LoadSuite("scenes/train.yaml");
  return s;
}
const scene::Suite& Robustness() {
  static const scene::Suite s = scene::LoadSuite("scenes/robustness.yaml");
  return s;
}

TEST(BreakingAxesFor, RobustnessAxesAgainstTheTrainingSuite) {
  EXPECT_EQ(SweepAxisNames(Robustness()),
            (std::vector<std::string>{"noise_level", "occlusion", "family", "deform_strength",
                                      "lid_angle_deg", "mask_error"}));
  const BreakingAxis noise = BreakingAxesFor(Train(), Robustness(), "noise_level")[0];
  EXPECT_EQ(noise.inside, 1.0);  // train.yaml's sensor level
  EXPECT_EQ(noise.end, 8.0);     // 2 x the largest test level (4)
  EXPECT_EQ(noise.grid, (std::vector<double>{2, 4}));
  EXPECT_DOUBLE_EQ(noise.tolerance, 0.7);
  const BreakingAxis occ = BreakingAxesFor(Train(), Robustness(), "occlusion")[0];
  EXPECT_DOUBLE_EQ(occ.inside, 0.65);  // centre of train.yaml's visib_fract [0.4, 0.9]
  EXPECT_LT(occ.end, occ.inside);
  EXPECT_EQ(occ.grid, (std::vector<double>{0.6, 0.4, 0.2}));
  const std::vector<BreakingAxis> lid = BreakingAxesFor(Train(), Robustness(), "lid_angle_deg");
  ASSERT_EQ(lid.size(), 2u);
  EXPECT_EQ(lid[0].grid, (std::vector<double>{140}));
  EXPECT_EQ(lid[1].grid, (std::vector<double>{45}));
  const BreakingAxis family = BreakingAxesFor(Train(), Robustness(), "family")[0];
  EXPECT_TRUE(family.categorical);
  EXPECT_EQ(family.end_label, "heldout");
  EXPECT_THROW(BreakingAxesFor(Train(), Train(), "noise_level"), InputError);  // no such axis
  EXPECT_THROW(BreakingAxesFor(Train(), Robustness(), "noise_level", 0.0), InputError);
}

TEST(BreakingSuite, OneCellWithTheValueAndSharedBatchSeeds) {
  const BreakingAxis noise = BreakingAxesFor(Train(), Robustness(), "noise_level")[0];
  const scene::Suite a = BreakingSuite(Robustness(), noise, 3.0, 2, 8);
  const scene::Suite b = BreakingSuite(Robustness(), noise, 5.0, 2, 8);
  EXPECT_EQ(a.NumCells(), 1);
  EXPECT_EQ(a.NumFrames(), 8);
  EXPECT_EQ(a.Cell(0).noise_level, 3.0);
  EXPECT_EQ(a.seed, b.seed);  // common random numbers across values
  EXPECT_NE(a.seed, BreakingSuite(Robustness(), noise, 3.0, 3, 8).seed);
  EXPECT_NE(a.name, b.name);  // distinct images for the AP
  // Same batch: the same scene layout, whatever the value.
  EXPECT_EQ(scene::SampleScene(a, 0).camera_from_world.t,
            scene::SampleScene(b, 0).camera_from_world.t);

  const BreakingAxis occ = BreakingAxesFor(Train(), Robustness(), "occlusion")[0];
  const scene::CellSpec c = BreakingSuite(Robustness(), occ, 0.3, 0, 4).Cell(0);
  EXPECT_EQ(c.occluders.probability, 1.0);
  EXPECT_DOUBLE_EQ(c.occluders.visib_fract.lo, 0.2);
  EXPECT_DOUBLE_EQ(c.occluders.visib_fract.hi, 0.4);
  const BreakingAxis lid = BreakingAxesFor(Train(), Robustness(), "lid_angle_deg")[0];
  const scene::Suite l = BreakingSuite(Robustness(), lid, 170.0, 0, 4);
  EXPECT_EQ(l.objects.categories, (std::vector<Category>{Category::kLaptop}));
  EXPECT_DOUBLE_EQ(l.Cell(0).deformation.lid_angle_deg.hi, 179.5);
  const BreakingAxis family = BreakingAxesFor(Train(), Robustness(), "family")[0];
  EXPECT_EQ(BreakingSuite(Robustness(), family, 1.0, 0, 4).Cell(0).family, "heldout");
  EXPECT_EQ(BreakingSuite(Robustness(), family, 0.0, 0, 4).Cell(0).family, "train");
}

TEST(Passes, ThresholdsOfTheReportedMetrics) {
  eval::Record r;
  r.has_prediction = true;
  r.errors.rotation_deg = 7;
  r.errors.translation_cm = 4;
  r.errors.iou_legacy = 0.6;
  r.errors.iou_true = 0.4;
  EXPECT_TRUE(Passes(r, "10deg5cm"));
  EXPECT_FALSE(Passes(r, "5deg5cm"));
  EXPECT_FALSE(Passes(r, "10deg2cm"));
  EXPECT_TRUE(Passes(r, "IoU50"));
  EXPECT_FALSE(Passes(r, "IoU50_true"));
  EXPECT_FALSE(Passes(r, "IoU75"));
  r.has_prediction = false;
  EXPECT_FALSE(Passes(r, "10deg10cm"));
  EXPECT_THROW(Passes(r, "accuracy"), InputError);
}

TEST(RecordShapes, SamplesEachRecordsOwnObject) {
  scene::Suite s = Robustness();
  s.axes.clear();
  s.frames = 2;
  std::vector<eval::Record> records;
  for (int f = 0; f < 2; ++f) {
    for (const scene::SceneObject& o : scene::SampleScene(s, f).objects) {
      eval::Record r;
      r.frame = f;
      r.instance = o.instance_id;
      r.category = o.shape.category;
      records.push_back(r);
    }
  }
  SamplingOptions so;
  so.dense_points = 512;
  so.query_points = 128;
  const std::vector<ShapeSample> a = RecordShapes(s, {}, records, 7, so);
  ASSERT_EQ(a.size(), records.size());
  size_t k = 0;
  for (int f = 0; f < 2; ++f) {
    for (const scene::SceneObject& o : scene::SampleScene(s, f).objects) {
      Vec3f lo, hi;
      o.shape.mesh.Bounds(&lo, &hi);
      EXPECT_TRUE(a[k].extents.isApprox((hi - lo).cast<double>(), 1e-9));
      EXPECT_EQ(a[k].points.size(), 512);
      ++k;
    }
  }
  // The same object sampled again is the same point set (CD 0).
  EXPECT_EQ(Chamfer(a[0].points, RecordShapes(s, {}, {records[0]}, 7, so)[0].points, 128), 0.0);
  eval::Record bad = records[0];
  bad.instance = 99;
  EXPECT_THROW(RecordShapes(s, {}, {bad}, 7, so), InputError);
  bad = records[0];
  bad.frame = 5;
  EXPECT_THROW(RecordShapes(s, {}, {bad}, 7, so), InputError);
}

}  // namespace
}  // namespace rbpsim::coverage
