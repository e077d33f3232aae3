// The report's 95 % intervals (bootstrap over images), checked statistically
// on synthetic oracle runs: over many independent 48-image runs the interval
// covers the mean of the 48-image figure in 80-96 % of them (nominal 95 %; the
// coverage of a very large run's value is printed: AP is biased at small sizes);
// averaging two independent cells narrows it by about 1/sqrt(2); a perfect
// estimator's interval is the point 100; the draws are seeded.

#include "eval/bootstrap_ci.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "eval/synthetic_runs.h"

namespace rbpsim::eval {
namespace {

using ::rbpsim::testing::OracleRecords;
using ::rbpsim::testing::SyntheticObjects;

baselines::OracleOptions Noise(uint64_t seed) {
  baselines::OracleOptions o;
  o.rotation_noise_deg = 4;
  o.translation_noise_m = 0.015;
  o.size_noise_rel = 0.08;
  o.failure_rate = 0.05;
  o.seed = seed;
  return o;
}

int Index(const char* name) {
  for (int k = 0; k < kNumReported; ++k)
    if (std::string(kReportedNames[k]) == name) return k;
  return -1;
}

TEST(BootstrapApIntervals, CoverTheFigureOfIndependentRunsAtTheMeasuredRate) {
  // What the interval is for: the figure a 48-image run estimates, i.e. the mean
  // of the AP over independent 48-image runs (120 of them, other seeds). The AP
  // of a large run (3000 images) is printed beside it: at 48 images the AP is a
  // biased statistic (the precision envelope over a noisy PR curve), and the
  // percentile bootstrap does not correct that bias.
  const auto large =
      ReportedValues(Summarize(OracleRecords(SyntheticObjects(3000, 99), Noise(1))).mean);
  constexpr int kTruthRuns = 120;
  std::array<double, kNumReported> truth{};
  for (int run = 0; run < kTruthRuns; ++run) {
    const auto values = ReportedValues(
        Summarize(OracleRecords(SyntheticObjects(48, 20000 + run), Noise(30000 + run))).mean);
    for (int k = 0; k < kNumReported; ++k) truth[k] += values[k] / kTruthRuns;
  }
  BootstrapOptions options;
  options.draws = 400;
  const char* metrics[] = {"IoU50", "IoU75", "5deg2cm", "5deg5cm", "10deg5cm"};
  constexpr int kMetrics = 5;
  constexpr int kRuns = 80;
  // One bootstrap per run gives every metric's interval (the draws resample
  // images, not metrics).
  std::array<int, kMetrics> covered{}, covered_large{};
  for (int run = 0; run < kRuns; ++run) {
    const auto records = OracleRecords(SyntheticObjects(48, 1000 + run), Noise(50 + run));
    options.seed = run;
    const auto intervals = BootstrapApIntervals({records}, options);
    for (int m = 0; m < kMetrics; ++m) {
      const int k = Index(metrics[m]);
      const Interval ci = intervals[k];
      ASSERT_LE(ci.low, ci.high) << metrics[m];
      covered[m] += ci.low <= truth[k] && truth[k] <= ci.high;
      covered_large[m] += ci.low <= large[k] && large[k] <= ci.high;
    }
  }
  for (int m = 0; m < kMetrics; ++m) {
    const char* name = metrics[m];
    const int k = Index(name);
    // Binomial(80, 0.95) gives 72..80 in 95 % of cases. The percentile bootstrap
    // at 48 images undercovers near the AP ceiling: measured (these seeds) IoU50
    // 72, IoU75 77, 5deg2cm 76, 5deg5cm 72, 10deg5cm 66 of 80 (mean AP 97.0).
    // The bound, 64 (80 %), is that measured behaviour with a margin, not the
    // nominal 95 %: README "Intervals in the reports" says so.
    EXPECT_GE(covered[m], 64) << name << ": " << covered[m] << "/" << kRuns
                              << " (mean of 48-image runs " << truth[k] << ", 3000-image run "
                              << large[k] << ")";
    std::printf("%-9s covered %d/%d (48-image mean %.2f); 3000-image value %.2f covered %d/%d\n",
                name, covered[m], kRuns, truth[k], large[k], covered_large[m], kRuns);
  }
}

TEST(BootstrapApIntervals, MeanOfTwoIndependentCellsIsNarrowerBySqrtTwo) {
  BootstrapOptions options;
  options.draws = 2000;
  const auto a = OracleRecords(SyntheticObjects(48, 5), Noise(3));
  const Interval one = BootstrapApIntervals({a}, options)[Index("5deg5cm")];
  const Interval two = BootstrapApIntervals({a, a}, options)[Index("5deg5cm")];
  const double ratio = (two.high - two.low) / (one.high - one.low);
  EXPECT_GT(ratio, 1 / std::sqrt(2.0) - 0.12) << ratio;
  EXPECT_LT(ratio, 1 / std::sqrt(2.0) + 0.12) << ratio;
}

TEST(BootstrapApIntervals, PerfectEstimatorIsOneHundredAndDrawsAreSeeded) {
  const auto objects = SyntheticObjects(20, 3);
  const auto perfect = OracleRecords(objects, baselines::OracleOptions{});
  for (const Interval& ci : BootstrapApIntervals({perfect})) {
    // 100 up to the rounding of the AP's sum over recall steps.
    EXPECT_NEAR(ci.low, 100.0, 1e-9);
    EXPECT_NEAR(ci.high, 100.0, 1e-9);
  }
  const auto noisy = OracleRecords(objects, Noise(4));
  BootstrapOptions o;
  const auto first = BootstrapApIntervals({noisy}, o), again = BootstrapApIntervals({noisy}, o);
  o.seed = 8;
  const auto other = BootstrapApIntervals({noisy}, o);
  bool differs = false;
  for (int k = 0; k < kNumReported; ++k) {
    EXPECT_EQ(first[k].low, again[k].low);
    EXPECT_EQ(first[k].high, again[k].high);
    differs = differs || first[k].low != other[k].low || first[k].high != other[k].high;
  }
  EXPECT_TRUE(differs);
  EXPECT_TRUE(std::isnan(BootstrapApIntervals({}, o)[0].low));
  o.draws = 10;
  EXPECT_THROW(BootstrapApIntervals({noisy}, o), InputError);
}

}  // namespace
}  // namespace rbpsim::eval
