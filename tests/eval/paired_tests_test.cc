#include "eval/paired_tests.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rbpsim::eval {
namespace {

TEST(PairedTests, NormalQuantileKnownValues) {
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-9);
  EXPECT_NEAR(NormalQuantile(0.995), 2.5758293035489, 1e-9);
  EXPECT_NEAR(NormalQuantile(0.025), -1.959963984540054, 1e-9);
}

// Wilson at 95 %: 8 / 10 gives centre (0.8 + 1.92 / 10) / 1.384 = 0.7168 and
// half-width 1.96 sqrt(0.016 + 0.00960) / 1.384 = 0.2266 -> [0.4902, 0.9433].
TEST(PairedTests, WilsonMatchesTheFormula) {
  const Interval i = WilsonInterval(8, 10, 0.95);
  EXPECT_NEAR(i.low, 0.4902, 1e-4);
  EXPECT_NEAR(i.high, 0.9433, 1e-4);
  // At p = 0 and 1 the interval stays inside [0, 1] and has positive width.
  const Interval zero = WilsonInterval(0, 20, 0.95), one = WilsonInterval(20, 20, 0.95);
  EXPECT_EQ(zero.low, 0.0);
  EXPECT_NEAR(zero.high, 0.1611, 1e-4);  // z^2 / (n + z^2) = 3.8415 / 23.8415
  EXPECT_NEAR(one.low, 1.0 - 0.1611, 1e-4);
  EXPECT_NEAR(one.high, 1.0, 1e-12);
  const Interval none = WilsonInterval(0, 0);
  EXPECT_EQ(none.low, 0.0);
  EXPECT_EQ(none.high, 1.0);
}

// The Wilson interval's exact coverage, sum over k of Bin(k; n, p) [p in CI(k)],
// stays near the nominal 95 % (it oscillates with n and p; 0.924 at n = 20,
// p = 0.05 is its known dip), unlike the normal interval's 0.64 there.
TEST(PairedTests, WilsonCoverageIsNearNominal) {
  double sum = 0.0;
  int cells = 0;
  for (int n : {20, 60, 200}) {
    for (double p : {0.05, 0.3, 0.5, 0.8, 0.95}) {
      double coverage = 0.0;
      for (int k = 0; k <= n; ++k) {
        const Interval iv = WilsonInterval(k, n, 0.95);
        if (iv.low <= p && p <= iv.high)
          coverage +=
              std::exp(std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0) +
                       k * std::log(p) + (n - k) * std::log(1 - p));
      }
      EXPECT_GT(coverage, 0.92) << n << " " << p;
      EXPECT_LT(coverage, 0.98) << n << " " << p;
      sum += coverage;
      ++cells;
    }
  }
  EXPECT_NEAR(sum / cells, 0.95, 0.01);
}

TEST(PairedTests, McNemarExact) {
  EXPECT_EQ(McNemarExactP(0, 0), 1.0);
  // 0 vs 5 discordant: 2 * 0.5^5 = 0.0625.
  EXPECT_NEAR(McNemarExactP(5, 0), 0.0625, 1e-12);
  EXPECT_NEAR(McNemarExactP(0, 5), 0.0625, 1e-12);
  // 2 vs 8: 2 * P(X <= 2), X ~ Bin(10, 1/2) = 2 * 56 / 1024.
  EXPECT_NEAR(McNemarExactP(2, 8), 112.0 / 1024, 1e-12);
  EXPECT_EQ(McNemarExactP(5, 5), 1.0);
  // Large n stays finite: Bin(2000, 1/2) at 900 vs 1100.
  const double p = McNemarExactP(900, 1100);
  EXPECT_GT(p, 0.0);
  EXPECT_LT(p, 1e-5);
}

// Holm on p = (0.01, 0.04, 0.03, 0.005), m = 4: sorted 0.005, 0.01, 0.03, 0.04 ->
// 4 * 0.005 = 0.02, 3 * 0.01 = 0.03, 2 * 0.03 = 0.06, max(0.06, 1 * 0.04) = 0.06.
TEST(PairedTests, HolmAdjust) {
  const std::vector<double> adjusted = HolmAdjust({0.01, 0.04, 0.03, 0.005});
  ASSERT_EQ(adjusted.size(), 4u);
  EXPECT_NEAR(adjusted[0], 0.03, 1e-12);
  EXPECT_NEAR(adjusted[1], 0.06, 1e-12);
  EXPECT_NEAR(adjusted[2], 0.06, 1e-12);
  EXPECT_NEAR(adjusted[3], 0.02, 1e-12);
  EXPECT_EQ(HolmAdjust({0.9, 0.8})[0], 1.0);
  EXPECT_TRUE(HolmAdjust({}).empty());
}

}  // namespace
}  // namespace rbpsim::eval
