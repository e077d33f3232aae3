#include "eval/regression.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "core/error.h"
#include "core/rng.h"
#include "eval/bootstrap_ci.h"
#include "eval/paired_tests.h"

namespace rbpsim::eval {
namespace {

using Key = std::tuple<std::string, int, int>;  // suite, frame, instance

Key KeyOf(const Record& r) { return {r.suite, r.frame, r.instance}; }

std::string Describe(const Key& k) {
  return fmt::format("{} frame {} object {}", std::get<0>(k), std::get<1>(k), std::get<2>(k));
}

bool SameBox(const Box9D& a, const Box9D& b) {
  constexpr double kTolerance = 1e-9;  // records.jsonl keeps doubles exactly
  return (a.camera_from_object.R - b.camera_from_object.R).cwiseAbs().maxCoeff() <= kTolerance &&
         (a.camera_from_object.t - b.camera_from_object.t).cwiseAbs().maxCoeff() <= kTolerance &&
         (a.size - b.size).cwiseAbs().maxCoeff() <= kTolerance;
}

// The thresholds of reported metric k, applied to one object against its own
// ground truth: IoU above the threshold; pose: matched at legacy IoU 0.1 and
// within both the degree and the centimetre threshold.
bool Passes(const Record& r, int k) {
  if (!r.has_prediction) return false;
  static constexpr double kIou[3] = {0.25, 0.5, 0.75};
  static constexpr double kDeg[5] = {5, 5, 10, 10, 10}, kCm[5] = {2, 5, 2, 5, 10};
  const ObjectErrors& e = r.errors;
  if (k < 3) return static_cast<float>(e.iou_legacy) > kIou[k];
  if (k < 6) return static_cast<float>(e.iou_true) > kIou[k - 3];
  return static_cast<float>(e.iou_legacy) > 0.1f && e.rotation_deg <= kDeg[k - 6] &&
         e.translation_cm <= kCm[k - 6];
}

}  // namespace

void RegressionOptions::Check() const {
  if (!(confidence > 0.0 && confidence < 1.0))
    ThrowInputError("--confidence must be in (0, 1) (got {})", confidence);
  if (!(min_effect >= 0.0)) ThrowInputError("--min-effect must be >= 0 (got {})", min_effect);
  if (resamples < 100) ThrowInputError("--resamples must be >= 100 (got {})", resamples);
  if (bootstrap < 100) ThrowInputError("--bootstrap must be >= 100 (got {})", bootstrap);
}

const char* VerdictName(Verdict verdict) {
  switch (verdict) {
    case Verdict::kWorse:
      return "FAIL";
    case Verdict::kBetter:
      return "better";
    default:
      return "ok";
  }
}

bool RegressionResult::failed() const {
  return std::any_of(metrics.begin(), metrics.end(),
                     [](const MetricComparison& m) { return m.verdict == Verdict::kWorse; });
}

void CheckPaired(const std::vector<Record>& baseline, const std::vector<Record>& run) {
  std::map<Key, const Record*> base;
  for (const Record& r : baseline)
    if (!base.emplace(KeyOf(r), &r).second)
      ThrowInputError("baseline: {} appears twice", Describe(KeyOf(r)));
  std::map<Key, const Record*> other;
  for (const Record& r : run)
    if (!other.emplace(KeyOf(r), &r).second)
      ThrowInputError("run: {} appears twice", Describe(KeyOf(r)));
  for (const auto& [key, r] : base)
    if (!other.count(key))
      ThrowInputError("{} is in the baseline but not in the run", Describe(key));
  for (const auto& [key, r] : other) {
    const auto it = base.find(key);
    if (it == base.end())
      ThrowInputError("{} is in the run but not in the baseline", Describe(key));
    const Record& b = *it->second;
    if (b.category != r->category)
      ThrowInputError("{}: category {} in the baseline, {} in the run", Describe(key),
                      CategoryName(b.category), CategoryName(r->category));
    if (!SameBox(b.gt, r->gt))
      ThrowInputError("{}: the ground-truth box differs (the suite's frames changed?)",
                      Describe(key));
    if (b.handle_visible != r->handle_visible)
      ThrowInputError("{}: handle visibility differs (the suite's frames changed?)", Describe(key));
  }
}

RegressionResult CompareRuns(const std::vector<Record>& baseline, const std::vector<Record>& run,
                             const RegressionOptions& options) {
  options.Check();
  CheckPaired(baseline, run);
  const std::vector<ImageMatches> base_images = MatchImages(baseline);
  const std::vector<ImageMatches> run_images = MatchImages(run);
  RBPSIM_CHECK_EQ(base_images.size(), run_images.size());
  const int n = static_cast<int>(base_images.size());

  RegressionResult result;
  result.options = options;
  result.num_images = n;
  result.num_objects = static_cast<int64_t>(baseline.size());
  // Baseline images are 0..n-1, run images n..2n-1 of one list, so that a
  // relabelled pair of systems is just two selections of it.
  std::vector<ImageMatches> images = base_images;
  images.insert(images.end(), run_images.begin(), run_images.end());
  ReportedApCalculator aps(images);
  std::vector<int> base_selection(n), run_selection(n);
  for (int i = 0; i < n; ++i) {
    base_selection[i] = i;
    run_selection[i] = n + i;
  }
  const auto base_values = aps(base_selection);
  const auto run_values = aps(run_selection);
  std::array<double, kNumReported> observed;
  for (int k = 0; k < kNumReported; ++k) observed[k] = run_values[k] - base_values[k];

  // Paired bootstrap (the interval): one draw of images serves every metric and
  // both systems.
  std::array<std::vector<double>, kNumReported> draws;
  for (int b = 0; b < options.bootstrap; ++b) {
    Rng rng = Rng::Derive(options.seed, {0, static_cast<uint64_t>(b)});
    for (int i = 0; i < n; ++i) {
      const int image = static_cast<int>(rng.UniformInt(0, n - 1));
      base_selection[i] = image;
      run_selection[i] = n + image;
    }
    const auto base = aps(base_selection);
    const auto other = aps(run_selection);
    for (int k = 0; k < kNumReported; ++k) draws[k].push_back(other[k] - base[k]);
  }
  // Paired approximate randomization (the p-values): swap the two systems'
  // outputs on each image with probability 1/2. If the systems are equally good,
  // their outputs on an image are exchangeable and the observed difference is
  // one draw of this distribution, so the test holds its level at any number of
  // images (the percentile bootstrap's tails are too light for 48 images).
  std::array<int64_t, kNumReported> as_low{}, as_high{};
  for (int b = 0; b < options.resamples; ++b) {
    Rng rng = Rng::Derive(options.seed, {1, static_cast<uint64_t>(b)});
    for (int i = 0; i < n; ++i) {
      const bool swap = rng.Bernoulli(0.5);
      base_selection[i] = swap ? n + i : i;
      run_selection[i] = swap ? i : n + i;
    }
    const auto base = aps(base_selection);
    const auto other = aps(run_selection);
    for (int k = 0; k < kNumReported; ++k) {
      const double d = other[k] - base[k];
      as_low[k] += d <= observed[k];
      as_high[k] += d >= observed[k];
    }
  }

  // Objects sorted by key, for McNemar's discordant pairs.
  std::map<Key, const Record*> base_by_key, run_by_key;
  for (const Record& r : baseline) base_by_key[KeyOf(r)] = &r;
  for (const Record& r : run) run_by_key[KeyOf(r)] = &r;

  std::vector<double> p_worse, p_better;
  const double denominator = options.resamples + 1.0;
  const double tail = 0.5 * (1.0 - options.confidence);
  for (int k = 0; k < kNumReported; ++k) {
    MetricComparison m;
    m.name = kReportedNames[k];
    m.baseline = base_values[k];
    m.run = run_values[k];
    m.difference = observed[k];
    std::sort(draws[k].begin(), draws[k].end());
    m.ci = {SortedQuantile(draws[k], tail), SortedQuantile(draws[k], 1.0 - tail)};
    m.p_worse = (1.0 + as_low[k]) / denominator;
    m.p_better = (1.0 + as_high[k]) / denominator;
    for (const auto& [key, r] : base_by_key) {
      const bool before = Passes(*r, k), after = Passes(*run_by_key.at(key), k);
      m.objects_lost += before && !after;
      m.objects_gained += !before && after;
    }
    m.p_mcnemar = McNemarExactP(m.objects_lost, m.objects_gained);
    p_worse.push_back(m.p_worse);
    p_better.push_back(m.p_better);
    result.metrics.push_back(m);
  }
  const std::vector<double> holm_worse = HolmAdjust(p_worse), holm_better = HolmAdjust(p_better);
  const double alpha = 1.0 - options.confidence;
  for (int k = 0; k < kNumReported; ++k) {
    MetricComparison& m = result.metrics[k];
    m.p_worse_holm = holm_worse[k];
    m.p_better_holm = holm_better[k];
    if (m.p_worse_holm < alpha && m.difference <= -options.min_effect)
      m.verdict = Verdict::kWorse;
    else if (m.p_better_holm < alpha && m.difference >= options.min_effect)
      m.verdict = Verdict::kBetter;
  }
  return result;
}

}  // namespace rbpsim::eval
