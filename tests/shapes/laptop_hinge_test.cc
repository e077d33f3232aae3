// The laptop's base and lid leave no slit at the hinge that rays can pass
// through. Base and lid boxes are kept a small gap apart (the part-free A2
// rule needs it); a filler shell around the hinge plugs the slit. Looking at
// the hinge from behind, along the bisector of the opening (the direction in
// which a line fits between the two boxes), a close narrow camera sees only
// laptop: every background pixel there is a ray through the slit.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "renderer/raycaster.h"
#include "shapes/deform.h"
#include "shapes/generate.h"
#include "shapes/param_space.h"

namespace rbpsim::shapes {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Mid-range laptop parameters of `family` with the given opening (degrees).
ShapeInstance Laptop(Family family, double opening_deg) {
  std::vector<double> p;
  for (const ParamSpec& s : ParamSpecs(Category::kLaptop)) {
    p.push_back(family == Family::kTrain ? 0.5 * (s.train_lo + s.train_hi)
                                         : 0.5 * (s.heldout_lo + s.heldout_hi));
  }
  p[4] = opening_deg;
  return GenerateFromParams(Category::kLaptop, family, p, /*scale=*/0.5);
}

// Camera at `distance` metres from the middle of the hinge, looking at it
// along `view` (object frame, unit); image x along the hinge (object z).
Pose CameraFromObject(const ShapeInstance& inst, const Vec3d& view, double distance) {
  const Vec3d z_cam = view.normalized();
  const Vec3d x_cam = (Vec3d::UnitZ() - Vec3d::UnitZ().dot(z_cam) * z_cam).normalized();
  const Vec3d y_cam = z_cam.cross(x_cam);
  Mat3d object_from_camera_r;
  object_from_camera_r << x_cam, y_cam, z_cam;
  const Vec3d eye =
      inst.scale * inst.articulation.hinge - distance * z_cam;  // metres, object frame
  return Pose::FromRt(object_from_camera_r, eye).Inverse();
}

// Background pixels of views of the hinge from behind: along the opening's
// bisector turned by `turns` (radians, about the hinge) and tilted by
// `tilts` toward the hinge axis.
int64_t BackgroundPixelsAtHinge(const ShapeInstance& inst, const TriangleMesh& mesh) {
  renderer::Raycaster raycaster;
  const renderer::MeshId id = raycaster.AddMesh(mesh);
  Camera camera;
  camera.width = 96;
  camera.height = 64;
  camera.fx = camera.fy = 2000.0;  // 0.1 mm per pixel at 0.2 m
  camera.cx = 47.5;
  camera.cy = 31.5;
  int64_t background = 0;
  const double half = 0.5 * inst.articulation.opening_angle;
  for (double turn : {-15.0, 0.0, 15.0}) {
    for (double tilt : {0.0, 40.0}) {
      const double a = half + turn * kDeg;
      const Vec3d view = std::cos(tilt * kDeg) * Vec3d(std::cos(a), std::sin(a), 0) +
                         std::sin(tilt * kDeg) * Vec3d::UnitZ();
      renderer::RenderScene scene;
      scene.objects.push_back({id, CameraFromObject(inst, view, 0.2), inst.scale, 1, 5});
      const renderer::Frame frame =
          raycaster.Render(scene, camera, renderer::RenderOptions::DepthOnly());
      for (float z : frame.depth.data) background += z == 0.0f;
    }
  }
  return background;
}

// The mesh without the hinge filler: lid faces whose vertices all lie close
// to the hinge axis (the boxes' faces span far more).
TriangleMesh WithoutFiller(const ShapeInstance& inst) {
  TriangleMesh out = inst.mesh;
  out.faces.clear();
  const Vec3d h = inst.articulation.hinge;
  for (size_t i = 0; i < inst.mesh.NumFaces(); ++i) {
    bool near = inst.face_part[i] == kPartLid;
    for (int k = 0; k < 3 && near; ++k) {
      const Vec3d q = inst.mesh.vertices[inst.mesh.faces[i][k]].cast<double>() - h;
      near = std::hypot(q.x(), q.y()) < 0.004;
    }
    if (!near) out.faces.push_back(inst.mesh.faces[i]);
  }
  return out;
}

TEST(LaptopHinge, NoBackgroundThroughTheHingeAtAnyOpening) {
  std::vector<ShapeInstance> laptops;
  for (double deg : {75.0, 90.0, 100.0}) laptops.push_back(Laptop(Family::kHeldOut, deg));
  for (double deg : {105.0, 120.0, 135.0}) laptops.push_back(Laptop(Family::kTrain, deg));
  // A2 turns the lid (and the filler) to the ends of the default opening range.
  for (double delta : {-2.0, 2.0}) {
    DeformationRecord d;
    d.kind = DeformKind::kLidRotation;
    d.lid_angle = delta;
    laptops.push_back(Deform(laptops[3], d));
  }
  EXPECT_NEAR(laptops[6].articulation.opening_angle, 20.0 * kDeg, 1e-9);
  EXPECT_NEAR(laptops[7].articulation.opening_angle, 175.0 * kDeg, 1e-9);
  for (const ShapeInstance& inst : laptops) {
    const std::string what =
        "opening " + std::to_string(inst.articulation.opening_angle / kDeg) + " deg";
    EXPECT_EQ(BackgroundPixelsAtHinge(inst, inst.mesh), 0) << what;
    // The views do look through the gap between the boxes: without the
    // filler they see background.
    const TriangleMesh bare = WithoutFiller(inst);
    ASSERT_LT(bare.NumFaces(), inst.mesh.NumFaces()) << what;
    ASSERT_GT(bare.NumFaces(), inst.mesh.NumFaces() - 100) << what;
    EXPECT_GT(BackgroundPixelsAtHinge(inst, bare), 0) << what;
  }
}

}  // namespace
}  // namespace rbpsim::shapes
