#include "core/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rbpsim {
namespace {

TEST(Rng, SameSeedSameSequence) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    differs |= x != c.NextU64();
  }
  EXPECT_TRUE(differs);
}

TEST(Rng, DeriveSeparatesStreams) {
  Rng a = Rng::Derive(7, {1, 2});
  Rng b = Rng::Derive(7, {2, 1});
  Rng c = Rng::Derive(7, {1, 2});
  const uint64_t x = a.NextU64();
  EXPECT_NE(x, b.NextU64());
  EXPECT_EQ(x, c.NextU64());
}

TEST(Rng, UniformMomentsMatchTheory) {
  Rng rng(1);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Uniform();
    ASSERT_GE(x, 0.0);
    ASSERT_LT(x, 1.0);
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  // Standard error of the mean is sqrt(1/12/n) ~ 6.5e-4; allow 5 sigma.
  EXPECT_NEAR(mean, 0.5, 3.3e-3);
  EXPECT_NEAR(var, 1.0 / 12.0, 2e-3);
}

TEST(Rng, NormalMomentsMatchTheory) {
  Rng rng(2);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  int within_one_sigma = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Normal(1.0, 2.0);
    sum += x;
    sum2 += x * x;
    within_one_sigma += std::abs(x - 1.0) < 2.0;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 1.0, 5 * 2.0 / std::sqrt(n));
  EXPECT_NEAR(var, 4.0, 0.06);
  EXPECT_NEAR(within_one_sigma / double(n), 0.6827, 0.005);
}

TEST(Rng, UniformIntCoversRangeEvenly) {
  Rng rng(3);
  std::vector<int> counts(6, 0);
  const int n = 60000;
  for (int i = 0; i < n; ++i) {
    const int64_t k = rng.UniformInt(-2, 3);
    ASSERT_GE(k, -2);
    ASSERT_LE(k, 3);
    ++counts[k + 2];
  }
  for (int c : counts) EXPECT_NEAR(c, n / 6.0, 5 * std::sqrt(n / 6.0));
}

}  // namespace
}  // namespace rbpsim
