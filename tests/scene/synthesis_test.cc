#include "scene/synthesis.h"

#include <gtest/gtest.h>

#include <cmath>

#include "scene/suite.h"

namespace rbpsim::scene {
namespace {

// Half-size REAL275 intrinsics keep the test fast; geometry is unchanged.
constexpr const char* kBase = R"(
seed: 5
frames: 40
camera: {K: [295.5, 295.1, 161.3, 122.1], width: 320, height: 240}
objects: {count: [3, 5], triangles: 1500}
camera_pose: {distance: [0.6, 0.9], elevation_deg: [30, 60]}
)";

Suite Make(const std::string& extra) { return ParseSuite(std::string(kBase) + extra, "test.yaml"); }

TEST(Synthesis, SameFrameIsIdentical) {
  const FrameSynthesizer synth(Make(R"(
sensor: {preset: kinect_v1}
segmentation: {dilate_px: [-1, 2], jitter_px: 1, miss_prob: 0.1}
occluders: {probability: 1.0, visib_fract: [0.4, 0.7]}
)"));
  const Observation a = synth.Synthesize(3), b = synth.Synthesize(3), c = synth.Synthesize(4);
  EXPECT_EQ(a.depth.data, b.depth.data);
  EXPECT_EQ(a.render.instance_ids.data, b.render.instance_ids.data);
  ASSERT_EQ(a.masks.size(), b.masks.size());
  for (size_t i = 0; i < a.masks.size(); ++i) EXPECT_EQ(a.masks[i].mask.data, b.masks[i].mask.data);
  EXPECT_NE(a.depth.data, c.depth.data);
  EXPECT_NE(a.depth.data, a.render.depth.data);  // the sensor did something
}

TEST(Synthesis, ObjectsStandUprightWithoutInterpenetration) {
  const Suite suite = Make("");
  for (int k = 0; k < 20; ++k) {
    const SampledScene s = SampleScene(suite, k);
    ASSERT_GE(s.objects.size(), 1u);
    for (size_t i = 0; i < s.objects.size(); ++i) {
      const auto& o = s.objects[i];
      EXPECT_NEAR((o.world_from_object.R * Vec3d::UnitY() - Vec3d::UnitY()).norm(), 0, 1e-9);
      EXPECT_NEAR(o.world_from_object.t.y(), 0.5 * o.shape.size.y(), 1e-9);  // on the table
      for (size_t j = 0; j < i; ++j) {
        const Vec3d d = o.world_from_object.t - s.objects[j].world_from_object.t;
        EXPECT_GE(std::hypot(d.x(), d.z()), o.footprint_radius_m + s.objects[j].footprint_radius_m +
                                                suite.table.min_gap_m - 1e-9);
      }
    }
    // The camera looks at the table from above within the elevation range.
    const Pose world_from_camera = s.camera_from_world.Inverse();
    const Vec3d forward = world_from_camera.R.col(2);
    const double elevation = std::asin(-forward.y()) * 180 / M_PI;
    EXPECT_GT(elevation, 20);
    EXPECT_LT(elevation, 70);
  }
}

TEST(Synthesis, OcclusionSearchHitsTheTargetRange) {
  for (const Range target : {Range{0.2, 0.4}, Range{0.5, 0.7}}) {
    const FrameSynthesizer synth(
        Make(fmt::format("occluders: {{probability: 1.0, visib_fract: [{}, {}], max_tries: 24}}\n",
                         target.lo, target.hi)));
    int targeted = 0, in_range = 0;
    for (int k = 0; k < synth.NumFrames(); ++k) {
      const Observation obs = synth.Synthesize(k);
      if (!obs.occluder) continue;
      ++targeted;
      // The final render's visib_fract of the target is what the search measured.
      for (const ObjectTruth& t : obs.objects) {
        if (t.instance_id != obs.occluder->target_instance) continue;
        EXPECT_NEAR(t.stats.visib_fract, obs.occluder->target_visib_fract, 1e-9);
        in_range += target.Contains(t.stats.visib_fract);
      }
    }
    EXPECT_GE(targeted, 36) << "most frames must find a target";
    EXPECT_GE(in_range, 0.95 * targeted) << target.lo << ".." << target.hi;
  }
}

TEST(Synthesis, SamplesBackprojectOntoTheGroundTruthObject) {
  const FrameSynthesizer synth(Make(""));  // ideal sensor, exact masks
  for (int k = 0; k < 4; ++k) {
    const Observation obs = synth.Synthesize(k);
    const std::vector<ObjectSample> samples = ExtractSamples(obs);
    ASSERT_FALSE(samples.empty());
    for (const ObjectSample& s : samples) {
      ASSERT_TRUE(s.gt.has_value());
      ASSERT_EQ(s.points.rows(), s.nocs.rows());
      const ObjectTruth* truth = nullptr;
      for (const auto& t : obs.objects) truth = t.instance_id == s.instance ? &t : truth;
      ASSERT_NE(truth, nullptr);
      EXPECT_EQ(s.points.rows(), truth->stats.px_count_visib);
      double max_err = 0;
      for (Eigen::Index i = 0; i < s.nocs.rows(); ++i) {
        // Per-point NOCS equals the renderer's NOCS map at that pixel.
        const Vec3d p = s.points.row(i).cast<double>().transpose();
        const Vec2d uv = obs.camera.Project(p);
        const int u = static_cast<int>(std::lround(uv.x())),
                  v = static_cast<int>(std::lround(uv.y()));
        for (int c = 0; c < 3; ++c)
          max_err =
              std::max<double>(max_err, std::fabs(s.nocs(i, c) - obs.render.nocs.at(u, v, c)));
      }
      EXPECT_LT(max_err, 1e-3) << "frame " << k << " instance " << s.instance;
    }
  }
}

TEST(Synthesis, SweepFactorsReachEveryObject) {
  const FrameSynthesizer synth(Make(R"(
sweep:
  mode: each
  axes:
    noise_level: [0, 2]
    family: [heldout]
)"));
  EXPECT_EQ(synth.NumFrames(), 3 * 40);
  const Observation obs = synth.Synthesize(2 * 40 + 1);  // the family cell
  EXPECT_EQ(obs.cell.family, "heldout");
  for (const auto& o : obs.scene.objects) EXPECT_EQ(o.shape.family, shapes::Family::kHeldOut);
  for (const ObjectSample& s : ExtractSamples(obs)) {
    EXPECT_EQ(s.factors.at("axis"), "family");
    EXPECT_EQ(s.factors.at("family"), "heldout");
    EXPECT_EQ(s.factors.count("visib_fract"), 1u);
  }
}

}  // namespace
}  // namespace rbpsim::scene

namespace rbpsim::scene {
namespace {

// objects.meshes: every object is the user's mesh (a tetrahedron), as a mug.
TEST(Synthesis, UserMeshesReplaceTheGenerators) {
  Suite suite = LoadSuite(std::string(RBPSIM_SOURCE_DIR) + "/tests/scene/data/good_meshes.yaml");
  suite.camera = Camera::Real275();
  const FrameSynthesizer synth(suite);
  const Observation obs = synth.Synthesize(0);
  ASSERT_FALSE(obs.objects.empty());
  for (const auto& o : obs.scene.objects) {
    EXPECT_EQ(o.shape.category, Category::kMug);
    EXPECT_EQ(o.shape.mesh.NumFaces(), 4u);
    EXPECT_NEAR(o.shape.scale, MeanSizeReal(Category::kMug).norm(),
                0.16 * MeanSizeReal(Category::kMug).norm());
  }
  int visible = 0;
  for (const auto& t : obs.objects) visible += t.stats.px_count_visib > 0;
  EXPECT_GT(visible, 0);
}

}  // namespace
}  // namespace rbpsim::scene
