#include "eval/box_iou.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/draw_vector.h"
#include "core/rng.h"

namespace rbpsim::eval {
namespace {

Mat3d RandomRotation(Rng& rng) {
  const Eigen::Vector4d c = DrawVector<4>([&] { return rng.Normal(); });
  const Eigen::Quaterniond q(c[0], c[1], c[2], c[3]);
  return q.normalized().toRotationMatrix();
}

Box9D MakeBox(const Mat3d& R, const Vec3d& t, const Vec3d& size) {
  Box9D box;
  box.camera_from_object = {R, t};
  box.size = size;
  return box;
}

Box9D RandomBox(Rng& rng) {
  // Size, then translation (z first), then rotation: one fixed order.
  const Vec3d size = DrawVector<3>([&] { return rng.Uniform(0.05, 0.3); });
  const double tz = rng.Uniform(0.5, 1.2);
  const Eigen::Vector2d txy = DrawVector<2>([&] { return rng.Uniform(-0.2, 0.2); });
  const Mat3d R = RandomRotation(rng);
  return MakeBox(R, Vec3d(txy.x(), txy.y(), tz), size);
}

bool Inside(const Box9D& box, const Vec3d& p) {
  const Vec3d q = box.camera_from_object.Inverse() * p;
  return (q.cwiseAbs().array() <= 0.5 * box.size.array()).all();
}

TEST(BoxIou, IdenticalBoxesHaveIouOne) {
  for (int seed = 0; seed < 50; ++seed) {
    Rng rng(seed);
    const Box9D box = RandomBox(rng);
    EXPECT_NEAR(TrueIou(box, box, false), 1.0, 1e-9);
    EXPECT_NEAR(LegacyNocsIou(box, box, false), 1.0, 1e-12);
    EXPECT_NEAR(IntersectionVolume(box, box), box.size.prod(), 1e-12);
  }
}

// formats_and_sensors.md §4: a 0.1 x 0.2 x 0.1 m box 0.6 m in front of the camera.
TEST(BoxIou, WorkedExampleXShift) {
  const Vec3d size(0.1, 0.2, 0.1);
  const Box9D gt = MakeBox(Mat3d::Identity(), Vec3d(0, 0, 0.6), size);
  const Box9D pred = MakeBox(Mat3d::Identity(), Vec3d(0.05, 0, 0.6), size);
  // True: half the box overlaps, 0.5 / 1.5.
  EXPECT_NEAR(TrueIou(pred, gt, false), 1.0 / 3.0, 1e-12);
  // Legacy: per corner k the "interval" [min(x,y,z), max(x,y,z)]. Every corner's
  // max is its z (0.65 or 0.55); the mins of the gt are (0.05, 0.05, -0.05, -0.05,
  // -0.1 x4), of the shifted box (0.1, 0.1, 0, 0, -0.1 x4). The shifted intervals
  // lie inside the gt ones, so IoU = prod(shifted lengths) / prod(gt lengths)
  // = (0.55/0.6) (0.45/0.5) (0.65/0.7) (0.55/0.6) = 0.7022.
  const double legacy = (0.55 / 0.6) * (0.45 / 0.5) * (0.65 / 0.7) * (0.55 / 0.6);
  EXPECT_NEAR(LegacyNocsIou(pred, gt, false), legacy, 1e-12);
  EXPECT_NEAR(legacy, 0.70, 0.005);
}

TEST(BoxIou, WorkedExampleZShift) {
  const Vec3d size(0.1, 0.2, 0.1);
  const Box9D gt = MakeBox(Mat3d::Identity(), Vec3d(0, 0, 0.6), size);
  const Box9D pred = MakeBox(Mat3d::Identity(), Vec3d(0, 0, 0.62), size);
  EXPECT_NEAR(TrueIou(pred, gt, false), 0.08 / 0.12, 1e-12);
  EXPECT_NEAR(LegacyNocsIou(pred, gt, false), 0.78, 0.005);  // doc: 0.78 vs true 0.67
}

TEST(BoxIou, LegacyDependsOnPositionTrueDoesNot) {
  const Vec3d size(0.1, 0.2, 0.1), shift(0.05, 0, 0);
  for (const Vec3d& t : {Vec3d(0, 0, 0.6), Vec3d(0, 0, 1.0), Vec3d(0.1, 0, 1.0)}) {
    const Box9D gt = MakeBox(Mat3d::Identity(), t, size);
    const Box9D pred = MakeBox(Mat3d::Identity(), t + shift, size);
    EXPECT_NEAR(TrueIou(pred, gt, false), 1.0 / 3.0, 1e-12);
  }
  const Box9D gt = MakeBox(Mat3d::Identity(), Vec3d(0, 0, 1.0), size);
  const Box9D pred = MakeBox(Mat3d::Identity(), Vec3d(0.05, 0, 1.0), size);
  EXPECT_GT(std::abs(LegacyNocsIou(pred, gt, false) - 0.7022), 0.05);
}

// A unit cube and the same cube turned 45 deg about z: the cross-section is a
// regular octagon of area 2 (sqrt(2) - 1).
TEST(BoxIou, RotatedCubeIsOctagonPrism) {
  const Box9D a = MakeBox(Mat3d::Identity(), Vec3d(0, 0, 2), Vec3d::Ones());
  const Box9D b = MakeBox(AxisAngle(Vec3d::UnitZ(), M_PI / 4), Vec3d(0, 0, 2), Vec3d::Ones());
  const double octagon = 2.0 * (std::sqrt(2.0) - 1.0);
  EXPECT_NEAR(IntersectionVolume(a, b), octagon, 1e-12);
  EXPECT_NEAR(TrueIou(a, b, false), octagon / (2.0 - octagon), 1e-12);
}

TEST(BoxIou, ContainedAndDisjointBoxes) {
  const Box9D big = MakeBox(Mat3d::Identity(), Vec3d(0, 0, 1), Vec3d(0.4, 0.4, 0.4));
  Rng rng(3);
  const Box9D small = MakeBox(RandomRotation(rng), Vec3d(0.01, 0.02, 1), Vec3d(0.1, 0.1, 0.1));
  EXPECT_NEAR(TrueIou(small, big, false), 0.001 / 0.064, 1e-12);
  const Box9D far = MakeBox(RandomRotation(rng), Vec3d(1, 0, 1), Vec3d(0.1, 0.1, 0.1));
  EXPECT_EQ(TrueIou(far, big, false), 0.0);
  EXPECT_EQ(IntersectionVolume(far, big), 0.0);
}

// The exact volume against a seeded Monte-Carlo estimate on random box pairs.
TEST(BoxIou, IntersectionVolumeMatchesMonteCarlo) {
  for (int seed = 0; seed < 20; ++seed) {
    Rng rng(100 + seed);
    const Box9D a = RandomBox(rng);
    Box9D b = RandomBox(rng);
    b.camera_from_object.t =
        a.camera_from_object.t + 0.05 * DrawVector<3>([&] { return rng.Normal(); });
    constexpr int kSamples = 200000;
    int hits = 0;
    for (int k = 0; k < kSamples; ++k) {
      const Vec3d local =
          DrawVector<3>([&] { return rng.Uniform(-0.5, 0.5); }).cwiseProduct(a.size);
      hits += Inside(b, a.camera_from_object * local);
    }
    const double fraction = static_cast<double>(hits) / kSamples;
    const double sigma = std::sqrt(fraction * (1 - fraction) / kSamples);
    EXPECT_NEAR(IntersectionVolume(a, b) / a.size.prod(), fraction, 5 * sigma + 1e-6)
        << "seed " << seed;
    EXPECT_NEAR(IntersectionVolume(a, b), IntersectionVolume(b, a), 1e-12);
  }
}

TEST(BoxIou, SymmetrySearchFindsYRotation) {
  const Box9D gt =
      MakeBox(AxisAngle(Vec3d(1, 1, 0).normalized(), 0.4), Vec3d(0, 0, 0.8), Vec3d(0.08, 0.2, 0.1));
  Box9D pred = gt;
  pred.camera_from_object.R = gt.camera_from_object.R * RotationY(2 * M_PI * 3 / 20);
  EXPECT_NEAR(TrueIou(pred, gt, true), 1.0, 1e-9);
  EXPECT_NEAR(LegacyNocsIou(pred, gt, true), 1.0, 1e-9);
  EXPECT_LT(TrueIou(pred, gt, false), 0.95);
  EXPECT_LT(LegacyNocsIou(pred, gt, false), 0.999);
}

TEST(BoxIou, NocsCornerOrder) {
  const Box9D box = MakeBox(Mat3d::Identity(), Vec3d::Zero(), Vec3d(2, 4, 6));
  const auto c = NocsCorners(box);
  EXPECT_EQ(c.col(0), Vec3d(1, 2, 3));
  EXPECT_EQ(c.col(1), Vec3d(1, 2, -3));
  EXPECT_EQ(c.col(2), Vec3d(-1, 2, 3));
  EXPECT_EQ(c.col(4), Vec3d(1, -2, 3));
  EXPECT_EQ(c.col(7), Vec3d(-1, -2, -3));
}

}  // namespace
}  // namespace rbpsim::eval
