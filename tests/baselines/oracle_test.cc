#include "baselines/oracle.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "eval/summary.h"

namespace rbpsim::baselines {
namespace {

std::vector<ObjectSample> Samples(int frames, bool all_cameras = false) {
  std::vector<ObjectSample> samples;
  for (int f = 0; f < frames; ++f)
    for (int k = 0; k < kNumCategories; ++k) {
      ObjectSample s;
      s.frame = f;
      s.instance = k + 1;
      s.category = all_cameras ? Category::kCamera : CategoryFromId(k);
      s.handle_visible = f % 2 == 0;
      Box9D gt;
      gt.camera_from_object = {AxisAngle(Vec3d(1, f, k).normalized(), 0.1 * f),
                               Vec3d(0.3 * (k - 2.5), 0.01 * f, 1.2)};
      gt.size = MeanSizeReal(s.category);
      s.gt = gt;
      samples.push_back(s);
    }
  return samples;
}

std::vector<eval::Record> Evaluate(OracleEstimator& oracle,
                                   const std::vector<ObjectSample>& samples) {
  const auto estimates = oracle.Estimate(samples);
  EXPECT_EQ(estimates.size(), samples.size());
  std::vector<eval::Record> records;
  for (size_t i = 0; i < samples.size(); ++i)
    records.push_back(eval::MakeRecord("oracle_test", samples[i], estimates[i]));
  return records;
}

TEST(Oracle, ZeroNoiseScoresHundredOnEveryMetric) {
  OracleEstimator oracle;
  const eval::Summary s = eval::Summarize(Evaluate(oracle, Samples(10)));
  ASSERT_EQ(s.per_class.size(), 6u);
  for (const auto& [category, m] : s.per_class) {
    SCOPED_TRACE(CategoryName(category));
    for (double v : {m.iou25, m.iou50, m.iou75, m.iou25_true, m.iou50_true, m.iou75_true,
                     m.deg5_cm2, m.deg5_cm5, m.deg10_cm2, m.deg10_cm5, m.deg10_cm10})
      EXPECT_NEAR(v, 100.0, 1e-9);
    EXPECT_LT(m.rotation_deg.p90, 1e-5);
    EXPECT_EQ(m.translation_cm.p90, 0.0);
    EXPECT_EQ(m.failure_rate, 0.0);
  }
}

// angle ~ |N(0, sigma)|: P(angle <= theta) = erf(theta / (sigma sqrt 2)).
TEST(Oracle, RotationRecallMatchesNoiseCdf) {
  OracleOptions options;
  options.rotation_noise_deg = 4.0;
  options.seed = 9;
  OracleEstimator oracle(options);
  const auto records = Evaluate(oracle, Samples(700, true));  // 4200 cameras (no symmetry)
  for (double theta : {2.0, 5.0, 10.0}) {
    int within = 0;
    for (const auto& r : records) within += r.errors.rotation_deg <= theta;
    const double p = std::erf(theta / (options.rotation_noise_deg * std::sqrt(2.0)));
    const double sigma = std::sqrt(p * (1 - p) / records.size());
    EXPECT_NEAR(static_cast<double>(within) / records.size(), p, 4 * sigma + 1e-3) << theta;
  }
  // Translation is untouched, so 5deg2cm is decided by rotation alone. All scores
  // are equal, so true positives are spread evenly over the ranking: precision is
  // about p at every recall level up to p, and AP = p * p, not p.
  const eval::Summary s = eval::Summarize(records);
  const double p5 = std::erf(5.0 / (4.0 * std::sqrt(2.0)));
  EXPECT_NEAR(s.mean.deg5_cm2 / 100, p5 * p5, 0.03);
}

TEST(Oracle, SeededPerObjectAndIndependentOfBatching) {
  OracleOptions options;
  options.rotation_noise_deg = 10;
  options.translation_noise_m = 0.02;
  options.size_noise_rel = 0.1;
  options.seed = 3;
  OracleEstimator a(options), b(options);
  const auto samples = Samples(4);
  const auto all = a.Estimate(samples);
  const std::vector<ObjectSample> reversed(samples.rbegin(), samples.rend());
  const auto back = b.Estimate(reversed);
  for (size_t i = 0; i < samples.size(); ++i) {
    const auto& x = all[i];
    const auto& y = back[samples.size() - 1 - i];
    EXPECT_EQ(x.box.camera_from_object.R, y.box.camera_from_object.R);
    EXPECT_EQ(x.box.size, y.box.size);
  }
  options.seed = 4;
  OracleEstimator c(options);
  EXPECT_NE(c.Estimate(samples)[0].box.camera_from_object.t, all[0].box.camera_from_object.t);
}

TEST(Oracle, FailuresAndBadOptions) {
  OracleOptions options;
  options.failure_rate = 1.0;
  OracleEstimator oracle(options);
  auto samples = Samples(1);
  samples[0].gt.reset();
  const auto estimates = oracle.Estimate(samples);
  EXPECT_EQ(estimates[0].failure, "oracle: no ground truth");
  EXPECT_EQ(estimates[1].failure, "oracle: simulated failure");
  EXPECT_FALSE(estimates[1].ok);
  OracleOptions bad;
  bad.rotation_noise_deg = -1;
  EXPECT_THROW(OracleEstimator{bad}, InputError);
  bad = {};
  bad.failure_rate = 1.5;
  EXPECT_THROW(OracleEstimator{bad}, InputError);
}

}  // namespace
}  // namespace rbpsim::baselines
