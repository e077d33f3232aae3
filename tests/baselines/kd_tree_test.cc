#include "baselines/kd_tree.h"

#include <gtest/gtest.h>

#include "core/draw_vector.h"
#include "core/rng.h"

namespace rbpsim::baselines {
namespace {

TEST(KdTree, NearestMatchesBruteForce) {
  for (int seed = 0; seed < 5; ++seed) {
    Rng rng(seed);
    const int n = 1 + 300 * seed;
    Points3f points(n, 3);
    for (int i = 0; i < n; ++i)
      points.row(i) << rng.Normal(), rng.Normal(),
          seed == 2 ? 0.f : static_cast<float>(rng.Normal());
    const KdTree tree(points);
    ASSERT_EQ(tree.size(), n);
    for (int k = 0; k < 200; ++k) {
      const Vec3f q = DrawVector<3>([&] { return rng.Normal(); }).cast<float>();
      float best = 1e30f;
      for (int i = 0; i < n; ++i)
        best = std::min(best, (points.row(i).transpose() - q).squaredNorm());
      float d2;
      const int found = tree.Nearest(q, &d2);
      EXPECT_FLOAT_EQ(d2, best);
      EXPECT_FLOAT_EQ((points.row(found).transpose() - q).squaredNorm(), best);
    }
  }
}

TEST(KdTree, DuplicatePoints) {
  Points3f points(50, 3);
  points.setConstant(1.f);
  const KdTree tree(points);
  float d2;
  EXPECT_GE(tree.Nearest(Vec3f(1, 1, 1), &d2), 0);
  EXPECT_EQ(d2, 0.f);
}

}  // namespace
}  // namespace rbpsim::baselines
