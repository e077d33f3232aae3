#include "core/pose.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"

namespace rbpsim {
namespace {

Mat3d RandomRotation(Rng& rng) {
  const Eigen::Quaterniond q(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal());
  return q.normalized().toRotationMatrix();
}

TEST(Pose, InverseOfInverseIsIdentityMap) {
  for (int seed = 0; seed < 200; ++seed) {
    Rng rng(seed);
    const Pose b_from_a{RandomRotation(rng), Vec3d(rng.Normal(), rng.Normal(), rng.Normal())};
    const Vec3d x_in_a(rng.Normal(), rng.Normal(), rng.Normal());
    const Vec3d x_in_b = b_from_a * x_in_a;
    EXPECT_LT((b_from_a.Inverse() * x_in_b - x_in_a).norm(), 1e-12);
    EXPECT_LT(((b_from_a * b_from_a.Inverse()).R - Mat3d::Identity()).norm(), 1e-12);
  }
}

TEST(Pose, CompositionAppliesRightOperandFirst) {
  const Pose c_from_b{AxisAngle(Vec3d::UnitZ(), M_PI / 2), Vec3d(1, 0, 0)};
  const Pose b_from_a{Mat3d::Identity(), Vec3d(0, 2, 0)};
  const Vec3d x_in_c = (c_from_b * b_from_a) * Vec3d(1, 0, 0);
  // b: (1,2,0); rotate 90 deg about z: (-2,1,0); shift: (-1,1,0).
  EXPECT_LT((x_in_c - Vec3d(-1, 1, 0)).norm(), 1e-12);
}

TEST(Pose, FromRtOrthonormalizes) {
  Mat3d noisy = AxisAngle(Vec3d(1, 2, 3), 0.7);
  noisy(0, 1) += 1e-4;
  const Pose p = Pose::FromRt(noisy, Vec3d::Zero());
  EXPECT_LT((p.R * p.R.transpose() - Mat3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(p.R.determinant(), 1.0, 1e-12);
}

TEST(Pose, RotationAngleOfKnownRotations) {
  EXPECT_NEAR(RotationAngle(AxisAngle(Vec3d::UnitX(), M_PI / 2), Mat3d::Identity()), M_PI / 2, 1e-12);
  EXPECT_NEAR(RotationAngle(AxisAngle(Vec3d::UnitY(), M_PI), Mat3d::Identity()), M_PI, 1e-7);
  EXPECT_EQ(RotationAngle(Mat3d::Identity(), Mat3d::Identity()), 0.0);
}

TEST(Pose, ToStringFormat) {
  const Pose p{Mat3d::Identity(), Vec3d(0.5, -1, 2)};
  EXPECT_EQ(p.ToString(), "Pose(R=[1, 0, 0, 0, 1, 0, 0, 0, 1], t=[0.5, -1, 2])");
}

TEST(Box9D, CornersSpanTheSizeAroundTheCentre) {
  Box9D box{Pose{Mat3d::Identity(), Vec3d(0, 0, 1)}, Vec3d(0.1, 0.2, 0.3)};
  const auto corners = box.CornersInCamera();
  EXPECT_LT((corners.col(0) - Vec3d(0.05, 0.1, 1.15)).norm(), 1e-12);
  EXPECT_LT((corners.col(7) - Vec3d(-0.05, -0.1, 0.85)).norm(), 1e-12);
  EXPECT_LT((corners.rowwise().mean() - Vec3d(0, 0, 1)).norm(), 1e-12);
}

}  // namespace
}  // namespace rbpsim
