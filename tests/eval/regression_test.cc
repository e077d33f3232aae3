// The gate's statistics, tested statistically on synthetic oracle runs (48
// images, ~210 objects like scenes/ci.yaml): an unchanged run passes, a known
// degradation fails on the metrics it touches and only there, and runs that
// differ only in the noise seed rarely fail (the false-alarm rate).

#include "eval/regression.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <numeric>
#include <set>

#include "core/error.h"
#include "eval/synthetic_runs.h"

namespace rbpsim::eval {
namespace {

using ::rbpsim::testing::OracleRecords;
using ::rbpsim::testing::SyntheticObjects;

constexpr int kFrames = 48;

// Fewer draws than the CLI's 10000 keep the tests fast: p resolution 1 / 2001 is
// still below Holm's smallest level 0.01 / 11; the interval does not decide.
RegressionOptions Fast() {
  RegressionOptions o;
  o.resamples = 2000;
  o.bootstrap = 500;
  return o;
}

// The CLI's randomization draws (so the verdicts are the CLI's), few bootstrap
// draws: the verdict does not use the interval.
RegressionOptions VerdictOnly() {
  RegressionOptions o;
  o.bootstrap = 100;
  return o;
}

baselines::OracleOptions Noise(double rotation_deg, uint64_t seed) {
  baselines::OracleOptions o;
  o.rotation_noise_deg = rotation_deg;
  o.translation_noise_m = 0.01;
  o.size_noise_rel = 0.05;
  o.failure_rate = 0.02;
  o.seed = seed;
  return o;
}

const std::set<std::string> kRotationMetrics = {"5deg2cm", "5deg5cm", "10deg2cm", "10deg5cm",
                                                "10deg10cm"};

std::string Table(const RegressionResult& r) {
  std::string s;
  for (const MetricComparison& m : r.metrics)
    s += m.name + ": " + std::to_string(m.baseline) + " -> " + std::to_string(m.run) +
         " p_worse_holm " + std::to_string(m.p_worse_holm) + " " + VerdictName(m.verdict) + "\n";
  return s;
}

std::set<std::string> Failed(const RegressionResult& r) {
  std::set<std::string> names;
  for (const MetricComparison& m : r.metrics)
    if (m.verdict == Verdict::kWorse) names.insert(m.name);
  return names;
}

TEST(ReportedAps, AllImagesInOrderEqualSummarize) {
  const auto objects = SyntheticObjects(kFrames);
  for (double rotation : {0.0, 3.0, 12.0}) {
    const std::vector<Record> records = OracleRecords(objects, Noise(rotation, 7));
    const std::vector<ImageMatches> images = MatchImages(records);
    ASSERT_EQ(images.size(), static_cast<size_t>(kFrames));
    std::vector<int> all(images.size());
    std::iota(all.begin(), all.end(), 0);
    const auto expected = ReportedValues(Summarize(records).mean);
    const auto got = ReportedAps(images, all);
    for (int k = 0; k < kNumReported; ++k) EXPECT_EQ(got[k], expected[k]) << kReportedNames[k];
  }
}

// Two copies of an image count twice: the APs of {0, 0} equal those of a
// record set holding image 0 twice under two frame numbers.
TEST(ReportedAps, RepeatedImagesCountTwice) {
  const auto objects = SyntheticObjects(2);
  const std::vector<Record> records = OracleRecords(objects, Noise(8.0, 3));
  std::vector<Record> doubled;
  for (const Record& r : records)
    if (r.frame == 0) {
      doubled.push_back(r);
      Record copy = r;
      copy.frame = 5;
      doubled.push_back(copy);
    }
  const auto expected = ReportedValues(Summarize(doubled).mean);
  const auto got = ReportedAps(MatchImages(records), {0, 0});
  for (int k = 0; k < kNumReported; ++k) EXPECT_NEAR(got[k], expected[k], 1e-9) << k;
}

TEST(Regression, UnchangedRunPasses) {
  const std::vector<Record> records = OracleRecords(SyntheticObjects(kFrames), Noise(2.0, 1));
  const RegressionResult r = CompareRuns(records, records, Fast());
  EXPECT_FALSE(r.failed());
  EXPECT_EQ(r.num_images, kFrames);
  ASSERT_EQ(r.metrics.size(), static_cast<size_t>(kNumReported));
  for (const MetricComparison& m : r.metrics) {
    EXPECT_EQ(m.difference, 0.0) << m.name;
    EXPECT_EQ(m.ci.low, 0.0) << m.name;
    EXPECT_EQ(m.ci.high, 0.0) << m.name;
    EXPECT_EQ(m.p_worse, 1.0) << m.name;
    EXPECT_EQ(m.objects_lost + m.objects_gained, 0) << m.name;
    EXPECT_EQ(m.verdict, Verdict::kOk) << m.name;
  }
}

TEST(Regression, IsDeterministic) {
  const auto objects = SyntheticObjects(kFrames);
  const auto a = OracleRecords(objects, Noise(2.0, 1)), b = OracleRecords(objects, Noise(3.0, 1));
  const RegressionResult r1 = CompareRuns(a, b, Fast()), r2 = CompareRuns(a, b, Fast());
  for (int k = 0; k < kNumReported; ++k) {
    EXPECT_EQ(r1.metrics[k].ci.low, r2.metrics[k].ci.low);
    EXPECT_EQ(r1.metrics[k].p_worse, r2.metrics[k].p_worse);
  }
}

// Oracle with 5 deg rotation noise against a baseline with 2 deg (no other
// noise, as `eval --oracle-rot-deg 5` vs 2): the rotation metrics must fail
// (5deg* lose about a third of the objects), the IoU metrics must not.
TEST(Regression, RotationNoiseFailsRotationMetricsOnly) {
  const auto objects = SyntheticObjects(kFrames);
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    baselines::OracleOptions two, five;
    two.rotation_noise_deg = 2.0;
    five.rotation_noise_deg = 5.0;
    two.seed = five.seed = seed;
    const RegressionResult r =
        CompareRuns(OracleRecords(objects, two), OracleRecords(objects, five), VerdictOnly());
    const std::set<std::string> failed = Failed(r);
    EXPECT_TRUE(failed.count("5deg2cm")) << seed << "\n" << Table(r);
    EXPECT_TRUE(failed.count("5deg5cm")) << seed << "\n" << Table(r);
    for (const std::string& name : failed)
      EXPECT_TRUE(kRotationMetrics.count(name)) << name << "\n" << Table(r);
  }
}

// The same with translation, size and failure noise on top: the rotation
// metrics still fail, IoU25/IoU50 (both IoUs) never do. IoU75 may: 5 deg of
// rotation really lowers the overlap of boxes already near 0.75 (a true
// effect, not a false alarm; measured in the README's gate section).
TEST(Regression, RotationNoiseWithOtherNoise) {
  const auto objects = SyntheticObjects(kFrames);
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const RegressionResult r = CompareRuns(OracleRecords(objects, Noise(2.0, seed)),
                                           OracleRecords(objects, Noise(5.0, seed)), VerdictOnly());
    const std::set<std::string> failed = Failed(r);
    EXPECT_TRUE(failed.count("5deg2cm")) << seed << "\n" << Table(r);
    EXPECT_TRUE(failed.count("5deg5cm")) << seed << "\n" << Table(r);
    for (const char* name : {"IoU25", "IoU50", "IoU25_true", "IoU50_true"})
      EXPECT_FALSE(failed.count(name)) << name << "\n" << Table(r);
  }
}

// An improvement is reported as "better" and never fails the gate.
TEST(Regression, ImprovementIsReportedNotFailed) {
  const auto objects = SyntheticObjects(kFrames);
  const RegressionResult r = CompareRuns(OracleRecords(objects, Noise(5.0, 4)),
                                         OracleRecords(objects, Noise(2.0, 4)), Fast());
  EXPECT_FALSE(r.failed());
  int better = 0;
  for (const MetricComparison& m : r.metrics) better += m.verdict == Verdict::kBetter;
  EXPECT_GE(better, 2);
}

// 100 pairs of runs that differ only in the oracle's noise seed: the gate
// (99 % confidence, Holm over 11 metrics, 1 point) must fail fewer than 5.
TEST(Regression, FalseAlarmsBelowFivePercent) {
  const auto objects = SyntheticObjects(kFrames);
  RegressionOptions options = Fast();
  options.bootstrap = 100;  // the verdict does not use it
  int alarms = 0, metric_alarms = 0;
  for (uint64_t pair = 0; pair < 100; ++pair) {
    const RegressionResult r =
        CompareRuns(OracleRecords(objects, Noise(3.0, 2 * pair + 1)),
                    OracleRecords(objects, Noise(3.0, 2 * pair + 2)), options);
    alarms += r.failed();
    metric_alarms += static_cast<int>(Failed(r).size());
  }
  std::printf("false alarms: %d of 100 pairs (%d metric verdicts of 1100)\n", alarms,
              metric_alarms);
  EXPECT_LT(alarms, 5);
}

// The gate's power against known degradations, 20 seeded pairs each (not run
// by ctest; the README's figures come from it):
//   build/tests/eval/eval_regression_test --gtest_also_run_disabled_tests
//       --gtest_filter='*MeasurePower*'
TEST(Regression, DISABLED_MeasurePower) {
  const auto objects = SyntheticObjects(kFrames);
  struct Change {
    const char* what;
    double rotation_deg, translation_m, failure_rate;
  };
  const Change changes[] = {{"none (seed only)", 3.0, 0.01, 0.02},
                            {"rotation 3 -> 3.5 deg", 3.5, 0.01, 0.02},
                            {"rotation 3 -> 4 deg", 4.0, 0.01, 0.02},
                            {"rotation 3 -> 5 deg", 5.0, 0.01, 0.02},
                            {"translation 1 -> 1.25 cm", 3.0, 0.0125, 0.02},
                            {"translation 1 -> 1.5 cm", 3.0, 0.015, 0.02},
                            {"failures 2 -> 5 %", 3.0, 0.01, 0.05},
                            {"failures 2 -> 8 %", 3.0, 0.01, 0.08}};
  for (const Change& c : changes) {
    int failed = 0;
    std::map<std::string, int> by_metric;
    for (uint64_t pair = 0; pair < 20; ++pair) {
      baselines::OracleOptions run = Noise(c.rotation_deg, 1000 + 2 * pair);
      run.translation_noise_m = c.translation_m;
      run.failure_rate = c.failure_rate;
      // Same seed as the baseline when only the level changes (paired noise),
      // another seed for the seed-only row.
      if (c.rotation_deg == 3.0 && c.translation_m == 0.01 && c.failure_rate == 0.02) run.seed += 1;
      const RegressionResult r = CompareRuns(OracleRecords(objects, Noise(3.0, 1000 + 2 * pair)),
                                             OracleRecords(objects, run), Fast());
      failed += r.failed();
      for (const std::string& name : Failed(r)) ++by_metric[name];
    }
    std::string metrics;
    for (const auto& [name, count] : by_metric) metrics += " " + name + ":" + std::to_string(count);
    std::printf("%-26s gate failed %2d/20; per metric%s\n", c.what, failed, metrics.c_str());
  }
}

TEST(Regression, MismatchedObjectsAreInputErrors) {
  const auto objects = SyntheticObjects(4);
  const std::vector<Record> a = OracleRecords(objects, Noise(2.0, 1));
  std::vector<Record> b = a;
  b.pop_back();
  EXPECT_THROW(CompareRuns(a, b), InputError);
  b = a;
  b[3].gt.camera_from_object.t.x() += 0.01;
  try {
    CompareRuns(a, b);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ground-truth box differs"), std::string::npos)
        << e.what();
  }
  RegressionOptions bad;
  bad.confidence = 1.0;
  EXPECT_THROW(CompareRuns(a, a, bad), InputError);
}

}  // namespace
}  // namespace rbpsim::eval
