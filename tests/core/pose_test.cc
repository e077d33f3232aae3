#include "core/pose.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/draw_vector.h"
#include "core/rng.h"
#include "testing/matchers.h"

namespace rbpsim {
namespace {

using ::rbpsim::testing::EigenNear;
using ::rbpsim::testing::PoseNear;

Mat3d RandomRotation(Rng& rng) {
  const Eigen::Vector4d c = DrawVector<4>([&] { return rng.Normal(); });
  const Eigen::Quaterniond q(c[0], c[1], c[2], c[3]);
  return q.normalized().toRotationMatrix();
}

TEST(Pose, InverseOfInverseIsIdentityMap) {
  for (int seed = 0; seed < 200; ++seed) {
    Rng rng(seed);
    const Mat3d R = RandomRotation(rng);
    const Pose b_from_a{R, DrawVector<3>([&] { return rng.Normal(); })};
    const Vec3d x_in_a = DrawVector<3>([&] { return rng.Normal(); });
    const Vec3d x_in_b = b_from_a * x_in_a;
    EXPECT_THAT(b_from_a.Inverse() * x_in_b, EigenNear(x_in_a, 1e-12));
    EXPECT_THAT((b_from_a * b_from_a.Inverse()).R, EigenNear(Mat3d::Identity(), 1e-12));
  }
}

TEST(Pose, CompositionAppliesRightOperandFirst) {
  const Pose c_from_b{AxisAngle(Vec3d::UnitZ(), M_PI / 2), Vec3d(1, 0, 0)};
  const Pose b_from_a{Mat3d::Identity(), Vec3d(0, 2, 0)};
  const Vec3d x_in_c = (c_from_b * b_from_a) * Vec3d(1, 0, 0);
  // b: (1,2,0); rotate 90 deg about z: (-2,1,0); shift: (-1,1,0).
  EXPECT_THAT(x_in_c, EigenNear(Vec3d(-1, 1, 0), 1e-12));
}

TEST(Pose, FromRtOrthonormalizes) {
  Mat3d noisy = AxisAngle(Vec3d(1, 2, 3), 0.7);
  noisy(0, 1) += 1e-4;
  const Pose p = Pose::FromRt(noisy, Vec3d::Zero());
  EXPECT_LT((p.R * p.R.transpose() - Mat3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(p.R.determinant(), 1.0, 1e-12);
}

TEST(Pose, RotationAngleOfKnownRotations) {
  EXPECT_NEAR(RotationAngle(AxisAngle(Vec3d::UnitX(), M_PI / 2), Mat3d::Identity()), M_PI / 2,
              1e-12);
  EXPECT_NEAR(RotationAngle(AxisAngle(Vec3d::UnitY(), M_PI), Mat3d::Identity()), M_PI, 1e-7);
  EXPECT_EQ(RotationAngle(Mat3d::Identity(), Mat3d::Identity()), 0.0);
}

TEST(Pose, ToStringFormat) {
  const Pose p{Mat3d::Identity(), Vec3d(0.5, -1, 2)};
  EXPECT_EQ(p.ToString(), "Pose(R=[1, 0, 0, 0, 1, 0, 0, 0, 1], t=[0.5, -1, 2])");
}

// The matchers print what a reviewer needs: the differences and the actual value.
TEST(PoseNear, ExplainsAMissWithBothDifferences) {
  const Pose truth{Mat3d::Identity(), Vec3d(0, 0, 1)};
  const Pose off{AxisAngle(Vec3d::UnitZ(), 2.0 * M_PI / 180.0), Vec3d(0, 0.003, 1)};
  EXPECT_THAT(off, PoseNear(truth, 2.5, 0.005));
  ::testing::StringMatchResultListener listener;
  EXPECT_FALSE(::testing::ExplainMatchResult(PoseNear(truth, 1.0, 0.005), off, &listener));
  EXPECT_THAT(listener.str(),
              ::testing::StartsWith("rotation differs by 2 deg, translation by 0.003 m"));
  EXPECT_EQ(::testing::DescribeMatcher<Pose>(PoseNear(truth, 1.0, 0.005)),
            "is within 1 deg and 0.005 m of Pose(R=[1, 0, 0, 0, 1, 0, 0, 0, 1], t=[0, 0, 1])");
}

TEST(EigenNear, ExplainsTheLargestDifferenceAndShape) {
  ::testing::StringMatchResultListener listener;
  EXPECT_FALSE(
      ::testing::ExplainMatchResult(EigenNear(Vec3d(1, 2, 3), 1e-6), Vec3d(1, 2.5, 3), &listener));
  EXPECT_THAT(listener.str(), ::testing::StartsWith("max |difference| 0.5 at (1, 0)"));
  // Shapes can differ only for dynamic-size matrices (fixed sizes do not compile).
  ::testing::StringMatchResultListener shape;
  EXPECT_FALSE(::testing::ExplainMatchResult(EigenNear(Eigen::MatrixXd::Zero(2, 1), 1e-6),
                                             Eigen::MatrixXd::Zero(3, 1), &shape));
  EXPECT_EQ(shape.str(), "has shape 3x1, expected 2x1");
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
