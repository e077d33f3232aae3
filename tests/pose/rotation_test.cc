#include "pose/rotation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/draw_vector.h"
#include "core/pose.h"
#include "core/rng.h"

namespace rbpsim::pose {
namespace {

void ExpectRotation(const Mat3d& R) {
  EXPECT_NEAR((R.transpose() * R - Mat3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
}

TEST(Rotation, PerpendicularInputsAreKept) {
  const Vec3d y(0, 1, 0), x(1, 0, 0);
  const AxisPair a = VerticalAxes(0.7, 0.2, y, x);
  EXPECT_NEAR((a.y - y).norm(), 0, 1e-12);
  EXPECT_NEAR((a.x - x).norm(), 0, 1e-12);
  const Mat3d R = RotationFromAxes(y, x, 0.7, 0.2, false);
  EXPECT_NEAR((R - Mat3d::Identity()).norm(), 0, 1e-12);
}

TEST(Rotation, HandMadeVectorsFollowTheFormula) {
  // Tolerance 1e-7: the official axis normalisation divides by |y×x| + 1e-8.
  // y and x in the xy plane, 60 degrees apart: theta - pi/2 = -30 degrees.
  // Confidences c_y = 3, c_x = 1: y turns by c_x/(c_y+c_x)·(-30°) = -7.5° about
  // axis y×x = -z, x by -(c_y/(c_y+c_x))·(-30°) = +22.5° about -z.
  const double deg = M_PI / 180;
  const Vec3d y(0, 1, 0);
  const Vec3d x(std::sin(60 * deg), std::cos(60 * deg), 0);  // angle to y = 60°
  const AxisPair a = VerticalAxes(3.0, 1.0, y, x);
  const Vec3d axis(0, 0, -1);
  const Vec3d y_expect = AxisAngle(axis, -7.5 * deg) * y;
  const Vec3d x_expect = AxisAngle(axis, 22.5 * deg) * x;
  EXPECT_NEAR((a.y - y_expect).norm(), 0, 1e-7);
  EXPECT_NEAR((a.x - x_expect).norm(), 0, 1e-7);
  EXPECT_NEAR(a.y.dot(a.x), 0, 1e-7);  // now perpendicular
  // y moved 7.5°, x moved 22.5°: the more confident vector moves less.
  EXPECT_NEAR(std::acos(a.y.dot(y)), 7.5 * deg, 1e-7);
  EXPECT_NEAR(std::acos(a.x.dot(x)), 22.5 * deg, 1e-7);
  const Mat3d R = RotationYFirst(a.y, a.x);
  ExpectRotation(R);
  EXPECT_NEAR((R.col(1) - a.y).norm(), 0, 1e-7);
  EXPECT_NEAR((R.col(0) - a.x).norm(), 0, 1e-7);
}

TEST(Rotation, SymmetricObjectsKeepGreen) {
  const Vec3d y = Vec3d(0.2, 0.9, -0.1).normalized();
  const Vec3d x = Vec3d(0.8, 0.3, 0.4).normalized();
  const Mat3d R = RotationFromAxes(y, x, 0.3, 0.9, /*y_symmetric=*/true);
  ExpectRotation(R);
  EXPECT_NEAR((R.col(1) - y).norm(), 0, 1e-12);
  // Non-symmetric: both move, y less when its confidence is higher.
  const Mat3d R2 = RotationFromAxes(y, x, 0.9, 0.1, false);
  const Mat3d R3 = RotationFromAxes(y, x, 0.1, 0.9, false);
  EXPECT_LT(std::acos(R2.col(1).dot(y)), std::acos(R3.col(1).dot(y)));
  EXPECT_LT(std::acos(R3.col(0).dot(x)), std::acos(R2.col(0).dot(x)));
}

TEST(Rotation, RandomInputsGiveRotations) {
  Rng rng(17);
  for (int i = 0; i < 200; ++i) {
    const Vec3d y = DrawVector<3>([&] { return rng.Normal(); }).normalized();
    const Vec3d x = DrawVector<3>([&] { return rng.Normal(); }).normalized();
    const double cy = rng.Uniform(0.01, 1), cx = rng.Uniform(0.01, 1);
    const AxisPair a = VerticalAxes(cy, cx, y, x);
    EXPECT_NEAR(a.y.dot(a.x), 0, 1e-6);
    ExpectRotation(RotationFromAxes(y, x, cy, cx, i % 2 == 0));
  }
}

}  // namespace
}  // namespace rbpsim::pose
