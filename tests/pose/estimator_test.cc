// RbpPoseEstimator through the torch-free interface: failures are recorded,
// results are deterministic for a seed and independent of batching.

#include <gtest/gtest.h>

#include "core/rng.h"
#include "pose/rbp_pose.h"

namespace rbpsim::pose {
namespace {

NetConfig Small() {
  NetConfig c = NetConfig::Cpu();
  c.preset = "custom";
  c.num_points = 128;
  c.prior_points = 128;
  return c;
}

std::vector<ObjectSample> Samples() {
  Rng rng(11);
  std::vector<ObjectSample> out;
  const int counts[] = {128, 300, 20, 60, 128};
  for (int i = 0; i < 5; ++i) {
    ObjectSample s;
    s.frame = 7;
    s.instance = i + 1;
    s.category = kAllCategories[i % 6];
    s.points.resize(counts[i], 3);
    for (int r = 0; r < counts[i]; ++r) {
      s.points.row(r) << rng.Normal(0, 0.05), rng.Normal(0, 0.05), 0.8 + rng.Normal(0, 0.02);
    }
    out.push_back(s);
  }
  return out;
}

EstimatorOptions Options(PoolMode pool, int batch) {
  EstimatorOptions o;
  o.runner.config = Small();
  o.runner.pool = pool;
  o.runner.seed = 5;
  o.runner.init_seed = 3;
  o.batch_size = batch;
  return o;
}

TEST(RbpPoseEstimator, RecordsFailuresAndGivesRotations) {
  RbpPoseEstimator est(Options(PoolMode::kRandom, 8));
  EXPECT_EQ(est.Name(), "rbp-pose-custom");
  const auto out = est.Estimate(Samples());
  ASSERT_EQ(out.size(), 5u);
  EXPECT_FALSE(out[2].ok);
  EXPECT_EQ(out[2].failure, "too few points (20 < 32)");
  for (int i : {0, 1, 3, 4}) {
    ASSERT_TRUE(out[i].ok) << out[i].failure;
    const Mat3d& R = out[i].box.camera_from_object.R;
    EXPECT_NEAR((R.transpose() * R - Mat3d::Identity()).norm(), 0, 1e-6);
    EXPECT_NEAR(R.determinant(), 1, 1e-6);
    EXPECT_GT(out[i].score, 0);
    EXPECT_LT(out[i].score, 1);
  }
}

TEST(RbpPoseEstimator, DeterministicForASeedAndIndependentOfBatching) {
  for (PoolMode pool : {PoolMode::kRandom, PoolMode::kStrided}) {
    RbpPoseEstimator a(Options(pool, 8)), b(Options(pool, 8)), c(Options(pool, 1));
    const auto ra = a.Estimate(Samples());
    const auto rb = b.Estimate(Samples());
    const auto rc = c.Estimate(Samples());
    for (size_t i = 0; i < ra.size(); ++i) {
      if (!ra[i].ok) continue;
      // Same seed, same batch: bit-identical.
      EXPECT_EQ(ra[i].box.camera_from_object.R, rb[i].box.camera_from_object.R);
      EXPECT_EQ(ra[i].box.size, rb[i].box.size);
      // One object per pass: same up to float rounding in the matrix products.
      EXPECT_NEAR((ra[i].box.camera_from_object.t - rc[i].box.camera_from_object.t).norm(), 0,
                  1e-5);
      EXPECT_NEAR((ra[i].box.camera_from_object.R - rc[i].box.camera_from_object.R).norm(), 0,
                  1e-4);
    }
  }
  // Another pooling seed gives other results (the rotation: with the official
  // init, N(0, 0.001), the size residual is ~0 but the unit axes still vary).
  auto o = Options(PoolMode::kRandom, 8);
  o.runner.seed = 6;
  RbpPoseEstimator d(o), e(Options(PoolMode::kRandom, 8));
  EXPECT_NE(d.Estimate(Samples())[0].box.camera_from_object.R,
            e.Estimate(Samples())[0].box.camera_from_object.R);
}

}  // namespace
}  // namespace rbpsim::pose
