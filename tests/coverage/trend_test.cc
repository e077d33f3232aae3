#include "coverage/trend.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "eval/paired_tests.h"

namespace rbpsim::coverage {
namespace {

// n outcomes from P(pass | x) = sigmoid(a + b x), x ~ U(0, 0.05), `per` per cluster.
void Draw(double a, double b, int n, int per, uint64_t seed, std::vector<double>* x,
          std::vector<int>* y, std::vector<int64_t>* clusters) {
  Rng rng(seed);
  for (int i = 0; i < n; ++i) {
    const double xi = rng.Uniform(0.0, 0.05);
    x->push_back(xi);
    y->push_back(rng.Uniform() < 1.0 / (1.0 + std::exp(-(a + b * xi))));
    clusters->push_back(i / per);
  }
}

TEST(FitLogistic, RecoversKnownCoefficients) {
  std::vector<double> x;
  std::vector<int> y;
  std::vector<int64_t> c;
  Draw(2.0, -80.0, 20000, 1, 3, &x, &y, &c);
  const LogisticFit f = FitLogistic(x, y);
  EXPECT_TRUE(f.converged);
  // Standard errors at n = 20000 are ~0.04 (a) and ~1.5 (b).
  EXPECT_NEAR(f.intercept, 2.0, 0.15);
  EXPECT_NEAR(f.slope, -80.0, 5.0);
}

TEST(FitLogistic, ConstantCovariateGivesThePassRate) {
  const std::vector<double> x(10, 0.3);
  const std::vector<int> y = {1, 1, 1, 0, 1, 1, 0, 1, 1, 1};  // 8 / 10
  const LogisticFit f = FitLogistic(x, y);
  EXPECT_NEAR(f(0.3), 0.8, 1e-3);  // the ridge moves it by < 1e-3
}

TEST(FitLogistic, SeparableSampleStaysFinite) {
  const std::vector<double> x = {0.01, 0.02, 0.03, 0.04, 0.05, 0.06};
  const std::vector<int> y = {1, 1, 1, 0, 0, 0};
  const LogisticFit f = FitLogistic(x, y);
  EXPECT_TRUE(std::isfinite(f.slope));
  EXPECT_LT(f.slope, 0);
  EXPECT_GT(f(0.01), 0.95);
  EXPECT_LT(f(0.06), 0.05);
}

TEST(FitLogistic, RejectsBadInput) {
  EXPECT_THROW(FitLogistic({}, {}), InputError);
  EXPECT_THROW(FitLogistic({0.1, 0.2}, {1}), InputError);
  EXPECT_THROW(FitLogistic({0.1}, {2}), InputError);
}

TEST(FitTrend, BandCoversTheTrueCurveAndSlopeIsNegative) {
  std::vector<double> x;
  std::vector<int> y;
  std::vector<int64_t> c;
  Draw(2.0, -60.0, 600, 4, 11, &x, &y, &c);
  TrendOptions o;
  o.bootstrap = 300;
  const Trend t = FitTrend(x, y, c, o);
  EXPECT_EQ(t.n, 600);
  EXPECT_EQ(t.clusters, 150);
  EXPECT_LT(t.slope_hi, 0.0);
  EXPECT_GT(t.share_slope_negative, 0.99);
  EXPECT_LT(t.slope_lo, t.fit.slope);
  EXPECT_GT(t.slope_hi, t.fit.slope);
  int covered = 0;
  for (size_t g = 0; g < t.grid.size(); ++g) {
    EXPECT_LE(t.band_lo[g], t.rate[g] + 1e-12);
    EXPECT_GE(t.band_hi[g], t.rate[g] - 1e-12);
    const double truth = 1.0 / (1.0 + std::exp(-(2.0 - 60.0 * t.grid[g])));
    covered += truth >= t.band_lo[g] && truth <= t.band_hi[g];
  }
  // Pointwise 95 % bands: almost every grid point covers the truth.
  EXPECT_GE(covered, static_cast<int>(t.grid.size()) - 4);
  // Bins: equal counts, Wilson intervals as eval computes them.
  ASSERT_EQ(t.bins.size(), 5u);
  int total = 0;
  for (const RateBin& b : t.bins) {
    EXPECT_EQ(b.n, 120);
    const eval::Interval w = eval::WilsonInterval(b.passes, b.n, 0.95);
    EXPECT_DOUBLE_EQ(b.lo, w.low);
    EXPECT_DOUBLE_EQ(b.hi, w.high);
    total += b.n;
  }
  EXPECT_EQ(total, 600);
  EXPECT_GT(t.bins.front().rate, t.bins.back().rate);
}

TEST(FitTrend, DeterministicForASeed) {
  std::vector<double> x;
  std::vector<int> y;
  std::vector<int64_t> c;
  Draw(1.0, -30.0, 200, 3, 5, &x, &y, &c);
  TrendOptions o;
  o.bootstrap = 50;
  const Trend a = FitTrend(x, y, c, o), b = FitTrend(x, y, c, o);
  EXPECT_EQ(a.band_lo, b.band_lo);
  EXPECT_EQ(a.slope_lo, b.slope_lo);
  o.seed = 2;
  EXPECT_NE(FitTrend(x, y, c, o).band_lo, a.band_lo);
}

TEST(FitTrend, RejectsBadInput) {
  EXPECT_THROW(FitTrend({0.1}, {1}, {}, {}), InputError);
  TrendOptions o;
  o.confidence = 1.0;
  EXPECT_THROW(FitTrend({0.1}, {1}, {0}, o), InputError);
}

TEST(Quantile, LinearInterpolation) {
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({1, 2, 3}, 1.0), 3.0);
  EXPECT_TRUE(std::isnan(Quantile({}, 0.5)));
}

}  // namespace
}  // namespace rbpsim::coverage
