#include "coverage/shape_coverage.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace rbpsim::coverage {
namespace {

// Small counts keep the tests fast; the README's figures use the defaults.
SamplingOptions Small(int refs) {
  SamplingOptions o;
  o.dense_points = 2048;
  o.query_points = 256;
  o.screen_points = 16;
  o.floor_shapes = 4;
  for (int p = 8; p < refs; p *= 2) o.prefixes.push_back(p);
  o.prefixes.push_back(refs);
  return o;
}

constexpr uint64_t kRefs = 11, kTests = 22;

ShapeDistribution Family(shapes::Family f) {
  ShapeDistribution d;
  d.family = f;
  d.triangles = 3000;
  return d;
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x / v.size();
  return s;
}

TEST(NearestByChamfer, PrunedSearchEqualsBruteForce) {
  const SamplingOptions o = Small(32);
  const auto refs = DrawShapes(Family(shapes::Family::kTrain), Category::kMug, 1, kRefs, 32, o);
  const auto tests = DrawShapes(Family(shapes::Family::kHeldOut), Category::kMug, 1, kTests, 6, o);
  for (const ShapeSample& t : tests) {
    const Nearest n = NearestByChamfer(t, refs, o);
    double best = 1e9;
    int index = -1;
    std::vector<double> at_prefix;
    for (size_t r = 0; r < refs.size(); ++r) {
      const double cd = Chamfer(t.points, refs[r].points, o.query_points);
      if (cd < best) {
        best = cd;
        index = static_cast<int>(r);
      }
      if (std::find(o.prefixes.begin(), o.prefixes.end(), static_cast<int>(r) + 1) !=
          o.prefixes.end())
        at_prefix.push_back(best);
    }
    EXPECT_EQ(n.index, index);
    EXPECT_NEAR(n.chamfer, best, 1e-9);
    ASSERT_EQ(n.best_at_prefix.size(), at_prefix.size());
    for (size_t k = 0; k < at_prefix.size(); ++k)
      EXPECT_NEAR(n.best_at_prefix[k], at_prefix[k], 1e-9);
  }
}

TEST(ShapeCoverage, TheTestDistributionItselfApproachesFullCoverage) {
  // References and tests from one distribution (different streams): the
  // nearest of K comes closer as K grows, and nearly every test shape ends
  // up within a few sampling floors.
  const int k = 128;
  const SamplingOptions o = Small(k);
  const ShapeDistribution d = Family(shapes::Family::kTrain);
  for (const Category c : {Category::kBottle, Category::kMug}) {
    const auto refs = DrawShapes(d, c, 3, kRefs, k, o);
    const auto tests = DrawShapes(d, c, 3, kTests, 16, o);
    const auto floors = DrawShapes(d, c, 3, kTests, 4, o, kSecondSurfaceKey);
    const CategoryCoverage cov = CompareShapes(c, refs, tests, floors, o);
    ASSERT_GE(cov.mmd_at_prefix.size(), 3u);
    for (size_t i = 1; i < cov.mmd_at_prefix.size(); ++i)
      EXPECT_LE(cov.mmd_at_prefix[i], cov.mmd_at_prefix[i - 1]) << CategoryName(c);
    // What is left above the sampling floor at least halves from K = 8 to 128.
    const double floor = cov.sampling_floor;
    EXPECT_LT(cov.mmd_at_prefix.back() - floor, 0.5 * (cov.mmd_at_prefix.front() - floor))
        << CategoryName(c) << " floor " << floor << " MMD " << cov.mmd_at_prefix.front() << " -> "
        << cov.mmd_at_prefix.back();
    EXPECT_GE(ShareWithin(cov.chamfer, {2.0 * cov.sampling_floor})[0], 0.9) << CategoryName(c);
    EXPECT_GE(ShareWithin(cov.box_ratio, {1.05})[0], 0.9) << CategoryName(c);
  }
}

TEST(ShapeCoverage, HeldOutFamilyScoresFartherThanTrainFamily) {
  const int k = 48;
  const SamplingOptions o = Small(k);
  for (const Category c : kAllCategories) {
    const auto refs = DrawShapes(Family(shapes::Family::kTrain), c, 5, kRefs, k, o);
    const auto same = DrawShapes(Family(shapes::Family::kTrain), c, 5, kTests, 8, o);
    const auto held = DrawShapes(Family(shapes::Family::kHeldOut), c, 5, kTests, 8, o);
    const CategoryCoverage a = CompareShapes(c, refs, same, {}, o);
    const CategoryCoverage b = CompareShapes(c, refs, held, {}, o);
    EXPECT_GT(Mean(b.chamfer), 1.2 * Mean(a.chamfer)) << CategoryName(c);
    if (c == Category::kLaptop) {
      // Held-out laptops open 75-100 deg, train 105-135: at least 5 deg apart.
      ASSERT_EQ(b.lid_gap_deg.size(), 8u);
      for (const double g : b.lid_gap_deg) EXPECT_GE(g, 5.0 - 1e-9);
    }
  }
}

TEST(ShapeCoverage, DrawingIsDeterministicAndAugmentationsArePaired) {
  const SamplingOptions o = Small(4);
  ShapeDistribution none = Family(shapes::Family::kTrain);
  const auto a = DrawShapes(none, Category::kCan, 9, kRefs, 4, o);
  const auto b = DrawShapes(none, Category::kCan, 9, kRefs, 4, o);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a[i].points.points(), b[i].points.points());
  // The same base shapes under A1 differ from, but stay near, the undeformed ones.
  ShapeDistribution a1 = none;
  a1.deform = shapes::DeformMode::kNonLinear;
  const auto c = DrawShapes(a1, Category::kCan, 9, kRefs, 4, o);
  for (int i = 0; i < 4; ++i) {
    const shapes::ShapeInstance s0 = MakeShape(none, Category::kCan, 9, kRefs, i);
    const shapes::ShapeInstance s1 = MakeShape(a1, Category::kCan, 9, kRefs, i);
    EXPECT_EQ(s0.params, s1.params);
    EXPECT_EQ(s1.deformation.kind, shapes::DeformKind::kNonLinear);
    EXPECT_GT(Chamfer(a[i].points, c[i].points, 256), 0.0);
  }
}

TEST(BoxRatio, IsTheLargestPerAxisRatio) {
  EXPECT_DOUBLE_EQ(BoxRatio(Vec3d(1, 2, 3), Vec3d(1, 2, 3)), 1.0);
  EXPECT_DOUBLE_EQ(BoxRatio(Vec3d(1, 2, 3), Vec3d(2, 2, 2.5)), 2.0);
  EXPECT_DOUBLE_EQ(BoxRatio(Vec3d(1, 1, 3), Vec3d(1, 1, 2)), 1.5);
}

TEST(ShareWithin, CountsValuesAtOrBelowEachThreshold) {
  EXPECT_EQ(ShareWithin({0.1, 0.2, 0.3, 0.4}, {0.0, 0.2, 0.35, 1.0}),
            (std::vector<double>{0.0, 0.5, 0.75, 1.0}));
}

}  // namespace
}  // namespace rbpsim::coverage
