#include "baselines/icp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/draw_vector.h"
#include "core/error.h"
#include "core/rng.h"

namespace rbpsim::baselines {
namespace {

// An asymmetric synthetic prior: a box surface with a ball on its +x side (a
// crude "mug"), normalized to the centred NOCS frame (tight box, diagonal 1).
Points3f SyntheticPrior(uint64_t seed) {
  Rng rng(seed);
  Points3f p(1024, 3);
  const Vec3d half(0.15, 0.4, 0.22);
  for (int i = 0; i < 1024; ++i) {
    Vec3d x;
    if (i < 800) {
      const int axis = static_cast<int>(rng.UniformInt(0, 2));
      for (int k = 0; k < 3; ++k) x[k] = rng.Uniform(-half[k], half[k]);
      x[axis] = rng.Bernoulli(0.5) ? half[axis] : -half[axis];
    } else {
      x = DrawVector<3>([&] { return rng.Normal(); }).normalized() * 0.1 + Vec3d(0.25, 0.2, 0);
    }
    p.row(i) = x.cast<float>().transpose();
  }
  const Eigen::RowVector3f lo = p.colwise().minCoeff(), hi = p.colwise().maxCoeff();
  p.rowwise() -= 0.5f * (lo + hi);
  p /= (hi - lo).norm();
  return p;
}

std::array<IcpCategoryModel, kNumCategories> Models(const Points3f& prior, const Vec3d& size) {
  std::array<IcpCategoryModel, kNumCategories> models;
  for (auto& m : models) m = {prior, size};
  return models;
}

// Observed: the prior at scale `scale`, posed by (R, t), keeping only the half
// facing the camera (points nearer than the centre), with 1 mm noise.
ObjectSample Observe(const Points3f& prior, double diag, const Mat3d& R, const Vec3d& t, Rng& rng) {
  ObjectSample s;
  s.category = Category::kMug;
  std::vector<Vec3f> kept;
  for (int i = 0; i < prior.rows(); ++i) {
    const Vec3d x = R * (prior.row(i).transpose().cast<double>() * diag) + t;
    if (x.z() > t.z()) continue;
    kept.push_back((x + 0.001 * DrawVector<3>([&] { return rng.Normal(); })).cast<float>());
  }
  s.points.resize(kept.size(), 3);
  for (size_t i = 0; i < kept.size(); ++i) s.points.row(i) = kept[i].transpose();
  return s;
}

TEST(Icp, CubeRotationsAreTheOctahedralGroup) {
  const auto rotations = CubeRotations();
  ASSERT_EQ(rotations.size(), 24u);
  EXPECT_TRUE(rotations[0].isIdentity());
  for (size_t i = 0; i < rotations.size(); ++i) {
    EXPECT_NEAR(rotations[i].determinant(), 1.0, 1e-12);
    for (size_t j = 0; j < i; ++j) EXPECT_GT((rotations[i] - rotations[j]).norm(), 0.5);
  }
}

TEST(Icp, RecoversPoseAndScaleOfAPartialView) {
  const Points3f prior = SyntheticPrior(1);
  const Vec3d mean_size(0.1, 0.2, 0.12);
  const IcpEstimator icp(Models(prior, mean_size));
  int good = 0;
  constexpr int kTrials = 10;
  for (int trial = 0; trial < kTrials; ++trial) {
    Rng rng(50 + trial);
    // Every draw in its own statement (or DrawVector): the same test cases
    // whatever order a compiler evaluates a call's arguments in.
    const double angle = rng.Uniform(0, M_PI);
    const Mat3d R = AxisAngle(DrawVector<3>([&] { return rng.Normal(); }).normalized(), angle);
    const double tz = rng.Uniform(0.6, 1.0), ty = rng.Uniform(-0.1, 0.1),
                 tx = rng.Uniform(-0.2, 0.2);
    const Vec3d t(tx, ty, tz);
    const double scale = rng.Uniform(0.85, 1.15);
    const ObjectSample sample = Observe(prior, scale * mean_size.norm(), R, t, rng);
    const PoseEstimate e = icp.EstimateOne(sample);
    ASSERT_TRUE(e.ok) << e.failure;
    const double rot_deg = RotationAngle(e.box.camera_from_object.R, R) * 180 / M_PI;
    const double trans_cm = (e.box.camera_from_object.t - t).norm() * 100;
    const double size_err = (e.box.size.norm() / (scale * mean_size.norm()) - 1);
    if (rot_deg < 5 && trans_cm < 1 && std::abs(size_err) < 0.05) ++good;
    EXPECT_GT(e.score, 0.0);
    EXPECT_LE(e.score, 1.0);
  }
  // A half view of this shape has flipped local minima that no cube start
  // escapes (seeded: 7 of these 10 converge to < 0.2 deg, 3 do not); require most.
  EXPECT_GE(good, 6);
}

// Moving every input point by up to 1e-6 m (far below the sensor's noise,
// the size of a float rounding difference between hosts) must not move the
// estimate by more than that change can explain: no jump to another of the
// cube starts' minima.
TEST(Icp, StableAgainstMicrometreInputChanges) {
  const Points3f prior = SyntheticPrior(1);
  const Vec3d mean_size(0.1, 0.2, 0.12);
  const IcpEstimator icp(Models(prior, mean_size));
  int jumps = 0;
  double worst_deg = 0.0;
  constexpr int kTrials = 40;
  for (int trial = 0; trial < kTrials; ++trial) {
    Rng rng(500 + trial);
    // Every draw in its own statement (or DrawVector): the same test cases
    // whatever order a compiler evaluates a call's arguments in.
    const double angle = rng.Uniform(0, M_PI);
    const Mat3d R = AxisAngle(DrawVector<3>([&] { return rng.Normal(); }).normalized(), angle);
    const double tz = rng.Uniform(0.6, 1.0), ty = rng.Uniform(-0.1, 0.1),
                 tx = rng.Uniform(-0.2, 0.2);
    const Vec3d t(tx, ty, tz);
    const ObjectSample sample = Observe(prior, mean_size.norm(), R, t, rng);
    ObjectSample moved = sample;
    for (int i = 0; i < moved.points.rows(); ++i) {
      for (int k = 0; k < 3; ++k)
        moved.points(i, k) += static_cast<float>(rng.Uniform(-1e-6, 1e-6));
    }
    const PoseEstimate a = icp.EstimateOne(sample);
    const PoseEstimate b = icp.EstimateOne(moved);
    ASSERT_TRUE(a.ok && b.ok);
    const double deg =
        RotationAngle(a.box.camera_from_object.R, b.box.camera_from_object.R) * 180 / M_PI;
    worst_deg = std::max(worst_deg, deg);
    jumps += deg > 1.0;
  }
  std::printf(
      "icp under 1e-6 m input changes: %d of %d estimates jumped > 1 deg, largest %.3g deg\n",
      jumps, kTrials, worst_deg);
  EXPECT_EQ(jumps, 0);
}

TEST(Icp, TooFewPointsIsAFailureNotACrash) {
  IcpEstimator icp(Models(SyntheticPrior(2), Vec3d(0.1, 0.1, 0.1)));
  ObjectSample s;
  s.points = Points3f::Random(5, 3);
  const auto estimates = icp.Estimate({s, s});
  ASSERT_EQ(estimates.size(), 2u);
  EXPECT_FALSE(estimates[0].ok);
  EXPECT_EQ(estimates[0].failure, "too few points (5 < 32)");
}

TEST(Icp, BadModelsAndOptionsAreInputErrors) {
  EXPECT_THROW(IcpEstimator(Models(Points3f(0, 3), Vec3d::Ones())), InputError);
  EXPECT_THROW(IcpEstimator(Models(SyntheticPrior(3), Vec3d(0.1, 0, 0.1))), InputError);
  IcpOptions options;
  options.max_scale = 0.1;
  EXPECT_THROW(IcpEstimator(Models(SyntheticPrior(3), Vec3d::Ones()), options), InputError);
}

}  // namespace
}  // namespace rbpsim::baselines
