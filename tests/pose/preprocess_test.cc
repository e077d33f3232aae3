#include "pose/preprocess.h"

#include <gtest/gtest.h>

#include <set>

#include "pose/pool_subset.h"

namespace rbpsim::pose {
namespace {

TEST(Preprocess, BackProjectsMaskedValidPixels) {
  Camera cam = Camera::Real275();
  DepthImage depth(640, 480, 1, 0.0f);
  LabelImage labels(640, 480, 1, 0);
  // A 10x10 patch of instance 3 at 0.8 m, with two holes in the depth.
  for (int v = 200; v < 210; ++v) {
    for (int u = 300; u < 310; ++u) {
      labels.at(u, v) = 3;
      depth.at(u, v) = 0.8f;
    }
  }
  depth.at(300, 200) = 0.0f;
  depth.at(301, 200) = std::numeric_limits<float>::quiet_NaN();
  depth.at(50, 50) = 1.0f;  // valid depth outside the mask
  PreprocessOptions opt;
  opt.num_points = 64;
  Rng rng(1);
  const auto r = Preprocess(depth, cam, labels, 3, Category::kMug, opt, rng);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.valid_pixels, 98);
  EXPECT_EQ(r.sample.points.rows(), 64);
  EXPECT_EQ(r.sample.instance, 3);
  for (int i = 0; i < 64; ++i) {
    const Vec3d p = r.sample.points.row(i).cast<double>();
    EXPECT_NEAR(p.z(), 0.8, 1e-6);
    const Vec2d uv = cam.Project(p);  // inverts the back-projection onto the patch
    EXPECT_NEAR(uv.x(), std::round(uv.x()), 1e-3);
    EXPECT_GE(uv.x(), 299.99);
    EXPECT_LE(uv.x(), 309.01);
    EXPECT_GE(uv.y(), 199.99);
    EXPECT_LE(uv.y(), 209.01);
  }
  // Enough pixels: sampled without replacement (all distinct).
  std::set<std::pair<float, float>> seen;
  for (int i = 0; i < 64; ++i) seen.insert({r.sample.points(i, 0), r.sample.points(i, 1)});
  EXPECT_EQ(seen.size(), 64u);
}

TEST(Preprocess, ShortCloudsAreResampledWithReplacement) {
  Points3f pts(5, 3);
  for (int i = 0; i < 5; ++i) pts.row(i) << i, 0, 1;
  Rng rng(3);
  const Points3f out = SamplePoints(pts, 12, rng);
  ASSERT_EQ(out.rows(), 12);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(out(i, 0), i);  // every point kept once
  for (int i = 5; i < 12; ++i) EXPECT_TRUE(out(i, 0) >= 0 && out(i, 0) <= 4);
}

TEST(Preprocess, TooFewPointsIsARecordedFailure) {
  Camera cam;
  DepthImage depth(64, 48, 1, 0.5f);
  MaskImage mask(64, 48, 1, 0);
  for (int u = 0; u < 10; ++u) mask.at(u, 5) = 1;
  Rng rng(0);
  const auto r = Preprocess(depth, cam, mask, Category::kCan, PreprocessOptions{}, rng);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.valid_pixels, 10);
  EXPECT_EQ(r.failure, "too few points (10 < 32)");
}

TEST(PoolSubset, StridedMatchesArange) {
  Rng rng(0);
  const auto s = PoolSubset(1028, 4, PoolMode::kStrided, rng);
  ASSERT_EQ(s.size(), 257u);
  for (size_t i = 0; i < s.size(); ++i) EXPECT_EQ(s[i], static_cast<int64_t>(4 * i));
  const auto s2 = PoolSubset(257, 4, PoolMode::kStrided, rng);
  ASSERT_EQ(s2.size(), 64u);
  EXPECT_EQ(s2.back(), 252);
}

TEST(PoolSubset, RandomIsASeededSubset) {
  Rng a(5), b(5), c(6);
  const auto sa = PoolSubset(1028, 4, PoolMode::kRandom, a);
  const auto sb = PoolSubset(1028, 4, PoolMode::kRandom, b);
  const auto sc = PoolSubset(1028, 4, PoolMode::kRandom, c);
  EXPECT_EQ(sa, sb);
  EXPECT_NE(sa, sc);
  ASSERT_EQ(sa.size(), 257u);
  std::set<int64_t> unique(sa.begin(), sa.end());
  EXPECT_EQ(unique.size(), 257u);
  EXPECT_GE(*unique.begin(), 0);
  EXPECT_LT(*unique.rbegin(), 1028);
}

}  // namespace
}  // namespace rbpsim::pose
