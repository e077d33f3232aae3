#include "core/camera.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace rbpsim {
namespace {

TEST(Camera, PresetsMatchTheOfficialIntrinsics) {
  const Camera real = Camera::Real275();
  EXPECT_DOUBLE_EQ(real.fx, 591.0125);
  EXPECT_DOUBLE_EQ(real.fy, 590.16775);
  EXPECT_DOUBLE_EQ(real.cx, 322.525);
  EXPECT_DOUBLE_EQ(real.cy, 244.11084);
  const Camera cam = Camera::FromPreset("CAMERA25");
  EXPECT_DOUBLE_EQ(cam.fx, 577.5);
  EXPECT_DOUBLE_EQ(cam.cy, 239.5);
  EXPECT_EQ(cam.width, 640);
  EXPECT_EQ(cam.height, 480);
}

TEST(Camera, BackprojectInvertsProject) {
  const Camera c = Camera::Real275();
  const Vec3d p(0.1, -0.05, 0.8);
  const Vec2d uv = c.Project(p);
  EXPECT_LT((c.Backproject(uv.x(), uv.y(), p.z()) - p).norm(), 1e-12);
  // The principal point is the pixel whose ray is the optical axis.
  EXPECT_LT((c.Backproject(c.cx, c.cy, 2.0) - Vec3d(0, 0, 2)).norm(), 1e-12);
}

TEST(Camera, KMatchesProject) {
  const Camera c = Camera::Camera25();
  const Vec3d p(0.2, 0.1, 1.5);
  const Vec3d h = c.K() * p;
  EXPECT_LT((h.head<2>() / h.z() - c.Project(p)).norm(), 1e-12);
}

TEST(Camera, BadInputThrows) {
  EXPECT_THROW(Camera::FromPreset("kinect"), InputError);
  Camera c;
  c.fx = -1;
  EXPECT_THROW(c.Check(), InputError);
  c = Camera();
  c.width = 0;
  EXPECT_THROW(c.Check(), InputError);
  EXPECT_NO_THROW(Camera().Check());
}

}  // namespace
}  // namespace rbpsim
