#pragma once
// The accuracy gate's statistics: a paired comparison of two evaluations of
// the same objects (same suite, seed and frames, so every ground-truth object
// is in both). For each reported AP:
//
//  * the difference's interval from a paired bootstrap over images (Koehn,
//    EMNLP 2004): draw the images with replacement, recompute the metric for
//    baseline and run on the same draw, read the interval from the draws.
//  * one-sided p-values from paired approximate randomization over images
//    (Noreen 1989; Riezler & Maxwell 2005): swap the two systems' outputs on
//    each image with probability 1/2 and count how often the relabelled
//    difference is at least as extreme as the observed one. It is exact under
//    "both systems are equally good" at any number of images; the percentile
//    bootstrap's p-values were not (3 false alarms in 100 seed-only pairs at a
//    nominal 1 %, see tests/eval/regression_test.cc).
//    Images, not objects, are the unit: the objects of one frame share the
//    camera, the occluder and the sensor noise. The whole AP is recomputed on
//    each draw (eval::ReportedApCalculator), so both are valid for APs.
//  * Holm's correction over the metrics for each direction (worse, better),
//    so the chance that an unchanged estimator fails on any metric stays below
//    1 - confidence.
//  * the verdict is "FAIL" only where the metric is worse with that confidence
//    *and* the observed drop is at least `min_effect` points; "better" likewise
//    for gains (reported, never failed); "ok" otherwise.
//  * McNemar's exact test on each object's own pass/fail at the metric's
//    thresholds, with the counts of objects lost and gained: informational (it
//    says which objects changed; the verdict uses the randomization test).

#include <cstdint>
#include <string>
#include <vector>

#include "eval/paired_tests.h"
#include "eval/record.h"
#include "eval/summary.h"

namespace rbpsim::eval {

struct RegressionOptions {
  double confidence = 0.99;  ///< family-wise confidence that a failed metric got worse
  double min_effect = 1.0;   ///< points; smaller drops (or gains) never change the verdict
  int resamples = 10000;     ///< randomization draws (the smallest p-value is 1 / (R + 1))
  int bootstrap = 10000;     ///< bootstrap draws (the interval only)
  uint64_t seed = 1;         ///< draw b: Rng::Derive(seed, {0 bootstrap | 1 randomization, b})
  /// Throws InputError when confidence is not in (0, 1), min_effect < 0, or
  /// resamples or bootstrap < 100.
  void Check() const;
};

enum class Verdict { kOk, kWorse, kBetter };
/// "ok", "FAIL", "better".
const char* VerdictName(Verdict verdict);

struct MetricComparison {
  std::string name;         ///< metrics.json's name, e.g. "10deg5cm"
  double baseline = 0.0;    ///< percent
  double run = 0.0;         ///< percent
  double difference = 0.0;  ///< run - baseline, points (negative = worse)
  Interval ci;              ///< bootstrap percentile interval of the difference at `confidence`
  double p_worse = 1.0;     ///< one-sided randomization p: (1 + #{draw <= observed}) / (R + 1)
  double p_better = 1.0;    ///< (1 + #{draw >= observed}) / (R + 1)
  double p_worse_holm = 1.0, p_better_holm = 1.0;  ///< Holm-adjusted over the metrics
  int64_t objects_lost = 0;    ///< objects passing in the baseline only (own ground truth)
  int64_t objects_gained = 0;  ///< objects passing in the run only
  double p_mcnemar = 1.0;      ///< exact two-sided McNemar p of lost vs gained
  Verdict verdict = Verdict::kOk;
};

struct RegressionResult {
  RegressionOptions options;
  int64_t num_images = 0;
  int64_t num_objects = 0;
  std::vector<MetricComparison> metrics;  ///< kReportedNames order
  /// True when any metric's verdict is kWorse.
  bool failed() const;
};

/// Throws InputError naming the first difference when the two record sets do
/// not describe the same objects: same (suite, frame, instance) keys, category,
/// ground-truth box and handle visibility.
void CheckPaired(const std::vector<Record>& baseline, const std::vector<Record>& run);

/// CheckPaired, then the comparison. Deterministic for given options.
RegressionResult CompareRuns(const std::vector<Record>& baseline, const std::vector<Record>& run,
                             const RegressionOptions& options = {});

}  // namespace rbpsim::eval
