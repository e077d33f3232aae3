#include "eval/pose_error.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rbpsim::eval {
namespace {

const Mat3d kGt = AxisAngle(Vec3d(0.3, -1, 0.2).normalized(), 1.1);

TEST(PoseError, SymmetricBottleRotatedAboutYHasZeroError) {
  for (double angle : {0.3, 1.7, M_PI}) {
    const Mat3d pred = kGt * AxisAngle(Vec3d::UnitY(), angle);
    EXPECT_NEAR(RotationErrorDeg(pred, kGt, UsesYSymmetry(Category::kBottle, true)), 0.0, 1e-6);
    EXPECT_NEAR(RotationErrorDeg(pred, kGt, false), angle * 180 / M_PI, 1e-6);
  }
}

TEST(PoseError, NinetyDegreesAboutX) {
  const Mat3d pred = kGt * AxisAngle(Vec3d::UnitX(), M_PI / 2);
  EXPECT_NEAR(RotationErrorDeg(pred, kGt, false), 90.0, 1e-9);
  // About x the y axis also turns by 90 deg, so the symmetric error is 90 too.
  EXPECT_NEAR(RotationErrorDeg(pred, kGt, true), 90.0, 1e-9);
}

TEST(PoseError, MugIsSymmetricOnlyWithHandleHidden) {
  EXPECT_TRUE(UsesYSymmetry(Category::kMug, false));
  EXPECT_FALSE(UsesYSymmetry(Category::kMug, true));
  EXPECT_TRUE(UsesYSymmetry(Category::kCan, true));
  EXPECT_TRUE(UsesYSymmetry(Category::kBowl, true));
  EXPECT_FALSE(UsesYSymmetry(Category::kCamera, false));
  EXPECT_FALSE(UsesYSymmetry(Category::kLaptop, false));
}

TEST(PoseError, ScaledRotationIsNormalizedByCubeRootOfDeterminant) {
  const Mat3d pred = kGt * AxisAngle(Vec3d::UnitZ(), 0.2);
  EXPECT_NEAR(RotationErrorDeg(0.37 * pred, 2.5 * kGt, false), 0.2 * 180 / M_PI, 1e-9);
}

TEST(PoseError, IdenticalRotationsGiveZeroNotNan) {
  // The official code's unclamped acos can give NaN here; ours is clamped.
  for (int i = 0; i < 100; ++i) {
    const Mat3d r = AxisAngle(Vec3d(1, i, 2).normalized(), 0.01 * i);
    EXPECT_EQ(RotationErrorDeg(r, r, false) >= 0.0, true);
    EXPECT_LT(RotationErrorDeg(r, r, false), 1e-5);
    EXPECT_LT(RotationErrorDeg(r, r, true), 1e-5);
  }
}

TEST(PoseError, TranslationAndSize) {
  EXPECT_NEAR(TranslationErrorCm(Vec3d(0.03, 0.04, 1), Vec3d(0, 0, 1)), 5.0, 1e-12);
  const Vec3d rel = RelativeSizeError(Vec3d(0.11, 0.18, 0.1), Vec3d(0.1, 0.2, 0.1));
  EXPECT_NEAR(rel.x(), 0.1, 1e-12);
  EXPECT_NEAR(rel.y(), 0.1, 1e-12);
  EXPECT_NEAR(rel.z(), 0.0, 1e-12);
}

}  // namespace
}  // namespace rbpsim::eval
