// Per-object visibility against closed forms: overlapping discs (lens area),
// a fully hidden object, truncation at the image border (amodal counts), the
// projected centre, and per-part pixel counts (mug-handle visibility).

#include <gtest/gtest.h>

#include <cmath>

#include "renderer/primitive_meshes.h"
#include "renderer/raycaster.h"

namespace rbpsim::renderer {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Area of the intersection of two circles (radii r1, r2, centres d apart).
double LensArea(double r1, double r2, double d) {
  if (d >= r1 + r2) return 0.0;
  if (d <= std::abs(r1 - r2)) return kPi * std::pow(std::min(r1, r2), 2);
  const double a1 = std::acos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1));
  const double a2 = std::acos((d * d + r2 * r2 - r1 * r1) / (2 * d * r2));
  return r1 * r1 * (a1 - std::sin(2 * a1) / 2) + r2 * r2 * (a2 - std::sin(2 * a2) / 2);
}

// A fronto-parallel disc (mesh radius 1, scaled to `radius`) centred at t.
ObjectInstance Disc(MeshId mesh, const Vec3d& t, double radius, uint16_t id) {
  ObjectInstance o;
  o.mesh = mesh;
  o.camera_from_object.t = t;
  o.scale = radius;
  o.instance_id = id;
  o.category_id = static_cast<uint16_t>(10 + id);
  return o;
}

class Visibility : public ::testing::Test {
 protected:
  Raycaster raycaster_;
  MeshId disc_ = raycaster_.AddMesh(MakeDisc(1.0, 720));
  Camera camera_ = Camera::Camera25();
};

TEST_F(Visibility, PartlyHiddenDiscMatchesLensArea) {
  RenderScene scene;
  // Front disc at z 0.5, back disc at z 0.8; image radii f r / z.
  scene.objects.push_back(Disc(disc_, Vec3d(-0.03, 0.0, 0.5), 0.05, 1));
  scene.objects.push_back(Disc(disc_, Vec3d(0.06, 0.01, 0.8), 0.08, 2));
  const Frame frame = raycaster_.Render(scene, camera_);
  const double f = camera_.fx;
  const double r1 = f * 0.05 / 0.5, r2 = f * 0.08 / 0.8;
  const Vec2d c1(f * -0.03 / 0.5, 0.0), c2(f * 0.06 / 0.8, f * 0.01 / 0.8);
  const double lens = LensArea(r1, r2, (c1 - c2).norm());
  ASSERT_GT(lens, 0.2 * kPi * r2 * r2);  // the overlap is substantial
  const double expected = 1.0 - lens / (kPi * r2 * r2);
  const ObjectStats& back = frame.objects[1];
  EXPECT_NEAR(back.visib_fract, expected, 0.01 * expected);
  EXPECT_NEAR(back.px_count_all, kPi * r2 * r2, 0.01 * kPi * r2 * r2);
  EXPECT_DOUBLE_EQ(frame.objects[0].visib_fract, 1.0);
  EXPECT_EQ(frame.objects[0].instance_id, 1);
  // The maps agree with the counts, and the category map carries the caller's ids.
  int64_t count2 = 0;
  for (int v = 0; v < camera_.height; ++v) {
    for (int u = 0; u < camera_.width; ++u) {
      if (frame.instance_ids.at(u, v) == 2) {
        ++count2;
        EXPECT_EQ(frame.category_ids.at(u, v), 12);
      }
    }
  }
  EXPECT_EQ(count2, back.px_count_visib);
  // The amodal mask covers the whole back disc, including the hidden part.
  int64_t mask_count = 0;
  for (uint8_t m : back.amodal_mask.data) mask_count += m;
  EXPECT_EQ(mask_count, back.px_count_all);
}

TEST_F(Visibility, FullyHiddenObjectHasNoVisiblePixels) {
  RenderScene scene;
  scene.objects.push_back(Disc(disc_, Vec3d(0.0, 0.0, 0.5), 0.1, 1));
  scene.objects.push_back(Disc(disc_, Vec3d(0.01, 0.0, 0.9), 0.05, 2));
  const Frame frame = raycaster_.Render(scene, camera_);
  const ObjectStats& hidden = frame.objects[1];
  EXPECT_EQ(hidden.px_count_visib, 0);
  EXPECT_GT(hidden.px_count_all, 1000);
  EXPECT_EQ(hidden.visib_fract, 0.0);
  EXPECT_TRUE(hidden.bbox_visib.empty());
  EXPECT_EQ(hidden.bbox_visib.x, -1);
  EXPECT_FALSE(hidden.bbox_obj.empty());
}

TEST_F(Visibility, TruncatedObjectCountsThePartOutsideTheImage) {
  RenderScene scene;
  // Centre projects to u = cx - 330 px: about 2/3 of the disc is left of the image.
  const double z = 0.6, r = 0.08;
  scene.objects.push_back(Disc(disc_, Vec3d(-330.0 * z / camera_.fx, 0.0, z), r, 1));
  const Frame frame = raycaster_.Render(scene, camera_);
  const ObjectStats& s = frame.objects[0];
  const double R = camera_.fx * r / z;
  EXPECT_NEAR(s.px_count_all, kPi * R * R, 0.01 * kPi * R * R);
  EXPECT_LT(s.visib_fract, 0.5);
  EXPECT_GT(s.visib_fract, 0.1);
  EXPECT_LT(s.bbox_obj.x, 0);  // amodal box extends past the left border
  EXPECT_EQ(s.bbox_visib.x, 0);
  EXPECT_NEAR(s.bbox_obj.w, 2 * R, 2.0);
}

TEST_F(Visibility, ProjectedCentreEqualsKt) {
  RenderScene scene;
  const Vec3d t(0.05, -0.03, 0.6);
  scene.objects.push_back(Disc(disc_, t, 0.04, 7));
  const Frame frame = raycaster_.Render(scene, camera_);
  double su = 0, sv = 0;
  int n = 0;
  for (int v = 0; v < camera_.height; ++v) {
    for (int u = 0; u < camera_.width; ++u) {
      if (frame.instance_ids.at(u, v) != 7) continue;
      su += u;
      sv += v;
      ++n;
    }
  }
  const Vec3d kt = camera_.K() * t;
  EXPECT_NEAR(su / n, kt.x() / kt.z(), 0.05);
  EXPECT_NEAR(sv / n, kt.y() / kt.z(), 0.05);
  // The NOCS of the centre pixel is the disc centre (0.5, 0.5, 0.5).
  const int u = static_cast<int>(std::lround(kt.x() / kt.z()));
  const int v = static_cast<int>(std::lround(kt.y() / kt.z()));
  EXPECT_NEAR(frame.nocs.at(u, v, 0), 0.5 + (u - kt.x() / kt.z()) * t.z() / camera_.fx / 0.04,
              1e-4);
  EXPECT_NEAR(frame.nocs.at(u, v, 2), 0.5, 1e-6);
}

TEST_F(Visibility, InstancesShareOneGeometry) {
  RenderScene scene;
  for (int k = 0; k < 3; ++k) {
    scene.objects.push_back(Disc(disc_, Vec3d(-0.12 + 0.12 * k, 0.0, 0.7), 0.04, k + 1));
  }
  const Frame frame = raycaster_.Render(scene, camera_);
  EXPECT_EQ(raycaster_.NumMeshes(), 1u);
  EXPECT_EQ(raycaster_.NumStoredTriangles(), 720u);
  const double R = camera_.fx * 0.04 / 0.7;
  for (const ObjectStats& s : frame.objects) {
    EXPECT_NEAR(s.px_count_visib, kPi * R * R, 0.01 * kPi * R * R);
  }
}

TEST_F(Visibility, PartCountsFollowAnOccludedPart) {
  // A disc whose right half (x > 0) is part 1 (a "handle"); a box hides it.
  const TriangleMesh mesh = MakeDisc(1.0, 720);
  std::vector<uint16_t> parts;
  for (const Vec3i& f : mesh.faces) {
    const float x = mesh.vertices[f[1]].x() + mesh.vertices[f[2]].x();
    parts.push_back(x > 0 ? 1 : 0);
  }
  const MeshId half = raycaster_.AddMesh(mesh, parts);
  RenderScene scene;
  scene.objects.push_back(Disc(half, Vec3d(0.0, 0.0, 0.6), 0.06, 1));
  Pose camera_from_box;
  camera_from_box.t = Vec3d(0.05, 0.0, 0.4);  // covers x in [0.0, 0.1] at z 0.35
  scene.supports.push_back(SupportPrimitive::Box(camera_from_box, Vec3d(0.1, 0.3, 0.1)));
  const Frame frame = raycaster_.Render(scene, camera_);
  const ObjectStats& s = frame.objects[0];
  ASSERT_EQ(s.part_px_all.size(), 2u);
  const double half_area = 0.5 * kPi * std::pow(camera_.fx * 0.06 / 0.6, 2);
  EXPECT_NEAR(s.part_px_all[0], half_area, 0.02 * half_area);
  EXPECT_NEAR(s.part_px_all[1], half_area, 0.02 * half_area);
  EXPECT_NEAR(s.part_px_visib[0], half_area, 0.02 * half_area);
  EXPECT_EQ(s.part_px_visib[1], 0);
  EXPECT_EQ(s.part_px_visib[0], s.px_count_visib);
  // The part map marks visible part-0 pixels with 1.
  int64_t ones = 0;
  for (uint16_t p : frame.part_ids.data) ones += p == 1;
  EXPECT_EQ(ones, s.part_px_visib[0]);
}

// The amodal rays of the first 31 objects are traced with an Embree ray mask
// that only their instance answers, the later ones against a scene of their
// own: both must give each object's count and mask as rendering it alone.
TEST_F(Visibility, AmodalCountsEqualRenderingEachObjectAlone) {
  RenderScene scene;
  // 34 discs in a slanted stack, each a little behind and beside the
  // previous one, so that every box overlaps a dozen others (a ray mask that
  // let another object answer would count its pixels).
  for (int k = 0; k < 34; ++k) {
    const double z = 0.6 + 0.002 * k;
    scene.objects.push_back(Disc(disc_, Vec3d(-0.1 + 0.006 * k, 0.004 * (k % 2), z), 0.03,
                                 static_cast<uint16_t>(k + 1)));
  }
  const Frame frame = raycaster_.Render(scene, camera_);
  ASSERT_EQ(frame.objects.size(), 34u);
  for (int k = 0; k < 34; ++k) {
    SCOPED_TRACE(k);
    RenderScene alone;
    alone.objects.push_back(scene.objects[k]);
    const Frame single = raycaster_.Render(alone, camera_);
    const ObjectStats& s = frame.objects[k];
    EXPECT_EQ(s.px_count_all, single.objects[0].px_count_visib);
    EXPECT_EQ(s.px_count_all, single.objects[0].px_count_all);
    EXPECT_EQ(s.amodal_box.x, single.objects[0].amodal_box.x);
    EXPECT_EQ(s.amodal_mask.data, single.objects[0].amodal_mask.data);
    if (k > 0) {
      EXPECT_LT(s.px_count_visib, s.px_count_all);  // partly hidden
    }
  }
}

// The amodal pass skips rays whose frame hit lies on a support plane that the
// object lies wholly in front of. A ball resting on a table: its counts equal
// rendering it alone; a ball sunk to its centre (not in front of the plane):
// the table hides its lower half, which the amodal count must still include.
TEST_F(Visibility, AmodalCountsAtATablePlaneEqualRenderingAlone) {
  TriangleMesh sphere = MakeUvSphere(1.0, 96, 48);
  NormalizeToNocsFrame(&sphere);
  RaycasterOptions portable_options;
  portable_options.avx512 = false;  // the portable pass culls the same way
  Raycaster portable(portable_options);
  // Camera at (0, 0.6, -0.6) in a y-up world, looking at the origin.
  Pose camera_from_world;
  const double a = std::sqrt(0.5);
  camera_from_world.R << -1, 0, 0, 0, -a, -a, 0, -a, a;
  camera_from_world.t = -camera_from_world.R * Vec3d(0.0, 0.6, -0.6);
  const double scale = 0.2;
  for (Raycaster* r : {&raycaster_, &portable}) {
    const MeshId ball = r->AddMesh(sphere);
    Vec3f lo, hi;
    r->MeshBounds(ball, &lo, &hi);
    for (const double lift : {1.0, 0.0}) {  // resting on the table, sunk to its centre
      SCOPED_TRACE(lift);
      RenderScene scene;
      Pose world_from_ball;
      world_from_ball.t = Vec3d(0.0, -lift * scale * lo.y(), 0.0);
      ObjectInstance o;
      o.mesh = ball;
      o.camera_from_object = camera_from_world * world_from_ball;
      o.scale = scale;
      o.instance_id = 1;
      scene.objects.push_back(o);
      const RenderScene alone = scene;
      scene.supports.push_back(SupportPrimitive::Plane(camera_from_world, 3.0, 3.0));
      const Frame frame = r->Render(scene, camera_);
      const Frame single = r->Render(alone, camera_);
      const ObjectStats& s = frame.objects[0];
      EXPECT_EQ(s.px_count_all, single.objects[0].px_count_visib);
      EXPECT_EQ(s.amodal_mask.data, single.objects[0].amodal_mask.data);
      if (lift == 0.0) {
        EXPECT_LT(s.px_count_visib, 0.95 * s.px_count_all);  // the table hides its lower part
      } else {
        EXPECT_EQ(s.px_count_visib, s.px_count_all);
      }
    }
  }
}

}  // namespace
}  // namespace rbpsim::renderer
