#include "scene/fast_normal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rbpsim::scene {
namespace {

// Moments, tails and the CDF of 2M ziggurat draws against the standard normal.
TEST(FastNormal, MatchesTheStandardNormal) {
  Rng rng(17);
  const int n = 2000000;
  const std::vector<double> cuts = {-3.0, -2.0, -1.0, -0.3, 0.0, 0.5, 1.5, 2.5, 3.6};
  std::vector<int> below(cuts.size(), 0);
  double s1 = 0, s2 = 0, s4 = 0;
  int beyond4 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = FastNormal(rng);
    s1 += x;
    s2 += x * x;
    s4 += x * x * x * x;
    beyond4 += std::fabs(x) > 4.0;
    for (size_t c = 0; c < cuts.size(); ++c) below[c] += x < cuts[c];
  }
  EXPECT_NEAR(s1 / n, 0.0, 5 / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, 5 * std::sqrt(96.0 / n));
  for (size_t c = 0; c < cuts.size(); ++c) {
    const double p = 0.5 * std::erfc(-cuts[c] / std::sqrt(2.0));
    EXPECT_NEAR(below[c] / double(n), p, 5 * std::sqrt(p * (1 - p) / n) + 1e-6) << cuts[c];
  }
  const double p4 = std::erfc(4.0 / std::sqrt(2.0));  // 6.3e-5: the tail sampler works
  EXPECT_NEAR(beyond4 / double(n), p4, 5 * std::sqrt(p4 / n));
}

TEST(FastNormal, DeterministicPerSeed) {
  Rng a(3), b(3);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(FastNormal(a), FastNormal(b));
}

}  // namespace
}  // namespace rbpsim::scene
