#include "report/regress_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "eval/bootstrap_ci.h"
#include "report/compare_report.h"
#include "report/metrics_json.h"
#include "report/records_io.h"

namespace rbpsim::report {
namespace {

using json = nlohmann::json;

const json& RunField(const EvalFolder& f, const char* key) {
  static const json kNull;
  const json& run = f.metrics.contains("run") ? f.metrics["run"] : kNull;
  return run.is_object() && run.contains(key) ? run[key] : kNull;
}

std::string RunString(const EvalFolder& f, const char* key) {
  const json& v = RunField(f, key);
  return v.is_string() ? v.get<std::string>() : v.dump();
}

json Describe(const EvalFolder& f) {
  return {{"dir", f.dir.string()},           {"suite", RunField(f, "suite")},
          {"seed", RunField(f, "seed")},     {"estimator", RunField(f, "estimator")},
          {"commit", RunField(f, "commit")}, {"num_frames", RunField(f, "num_frames")}};
}

std::string Pvalue(double p) {
  return p < 1e-3 ? fmt::format("{:.1e}", p) : fmt::format("{:.3f}", p);
}

std::string Difference(const eval::MetricComparison& m) {
  return fmt::format("{:+.1f} [{:+.1f}, {:+.1f}]", m.difference, m.ci.low, m.ci.high);
}

std::string Header(const eval::RegressionResult& r, const EvalFolder& baseline,
                   const EvalFolder& run) {
  return fmt::format(
      "{} ({}, {}) vs baseline {} ({}, {}): suite {}, seed {}, {} images, {} objects; "
      "paired randomization test ({} draws) and bootstrap intervals ({} draws) over images, "
      "seed {}, Holm over {} metrics, "
      "fail = worse at {:g}% confidence and by >= {:g} points",
      run.dir.string(), RunString(run, "estimator"), RunString(run, "commit"),
      baseline.dir.string(), RunString(baseline, "estimator"), RunString(baseline, "commit"),
      RunString(baseline, "suite"), RunString(baseline, "seed"), r.num_images, r.num_objects,
      r.options.resamples, r.options.bootstrap, r.options.seed, r.metrics.size(),
      100 * r.options.confidence, r.options.min_effect);
}

std::string Conclusion(const eval::RegressionResult& r) {
  std::vector<std::string> worse, better;
  for (const auto& m : r.metrics) {
    if (m.verdict == eval::Verdict::kWorse) worse.push_back(m.name);
    if (m.verdict == eval::Verdict::kBetter) better.push_back(m.name);
  }
  std::string s = worse.empty() ? "PASS: no metric is significantly worse"
                                : fmt::format("FAIL: worse on {}", fmt::join(worse, ", "));
  if (!better.empty()) s += fmt::format("; better on {}", fmt::join(better, ", "));
  return s;
}

}  // namespace

EvalFolder ReadEvalFolder(const fs::path& dir) {
  if (!fs::is_directory(dir))
    ThrowInputError("{}: not a folder (an eval folder is needed)", dir.string());
  EvalFolder f;
  f.dir = dir;
  f.metrics = ReadMetricsJson(dir / "metrics.json");
  f.records = ReadRecordsJsonl(dir / "records.jsonl");
  if (f.records.empty()) ThrowInputError("{}: no records", (dir / "records.jsonl").string());
  return f;
}

void CheckComparable(const EvalFolder& baseline, const EvalFolder& run) {
  for (const char* key : {"suite", "seed", "num_frames"}) {
    const json &a = RunField(baseline, key), &b = RunField(run, key);
    if (a != b)
      ThrowInputError("{} and {} are not comparable: run.{} is {} in the baseline, {} in the run",
                      baseline.dir.string(), run.dir.string(), key, a.dump(), b.dump());
  }
  auto frames = [](const EvalFolder& f) {
    std::set<std::pair<std::string, int>> s;
    for (const eval::Record& r : f.records) s.insert({r.suite, r.frame});
    return s;
  };
  const auto a = frames(baseline), b = frames(run);
  for (const auto& [suite, frame] : a)
    if (!b.count({suite, frame}))
      ThrowInputError("{} and {} are not comparable: frame {} of {} is in the baseline only",
                      baseline.dir.string(), run.dir.string(), frame, suite);
  for (const auto& [suite, frame] : b)
    if (!a.count({suite, frame}))
      ThrowInputError("{} and {} are not comparable: frame {} of {} is in the run only",
                      baseline.dir.string(), run.dir.string(), frame, suite);
  try {
    eval::CheckPaired(baseline.records, run.records);
  } catch (const InputError& e) {
    ThrowInputError("{} and {} are not comparable: {}", baseline.dir.string(), run.dir.string(),
                    e.what());
  }
}

std::string RegressionText(const eval::RegressionResult& r, const EvalFolder& baseline,
                           const EvalFolder& run) {
  std::string s = Header(r, baseline, run) + "\n\n";
  s += fmt::format("{:<11} {:>8} {:>8}  {:<24} {:>8} {:>8}  {:>11}  {}\n", "metric", "baseline",
                   "run", "difference [CI]", "p worse", "p better", "lost/gained", "verdict");
  for (const auto& m : r.metrics)
    s += fmt::format("{:<11} {:>8.1f} {:>8.1f}  {:<24} {:>8} {:>8}  {:>5}/{:<5}  {}\n", m.name,
                     m.baseline, m.run, Difference(m), Pvalue(m.p_worse_holm),
                     Pvalue(m.p_better_holm), m.objects_lost, m.objects_gained,
                     eval::VerdictName(m.verdict));
  return s + Conclusion(r) + "\n";
}

std::string RegressionMarkdown(const eval::RegressionResult& r, const EvalFolder& baseline,
                               const EvalFolder& run) {
  std::string s =
      fmt::format("### rbpsim regress: {}\n\n{}\n\n", Conclusion(r), Header(r, baseline, run));
  s += fmt::format(
      "| metric | baseline | run | difference [{:g}% CI] | p worse (Holm) | p better (Holm) | "
      "objects lost / gained (McNemar p) | verdict |\n",
      100 * r.options.confidence);
  s += "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n";
  for (const auto& m : r.metrics)
    s +=
        fmt::format("| {} | {:.1f} | {:.1f} | {} | {} | {} | {} / {} ({}) | {} |\n", m.name,
                    m.baseline, m.run, Difference(m), Pvalue(m.p_worse_holm),
                    Pvalue(m.p_better_holm), m.objects_lost, m.objects_gained, Pvalue(m.p_mcnemar),
                    m.verdict == eval::Verdict::kWorse ? "**FAIL**" : eval::VerdictName(m.verdict));
  s += "\nValues in percent (NOCS-style AP, mean over classes), differences in points "
       "(run - baseline). Objects lost / gained: objects passing the metric's thresholds "
       "against their own ground truth in the baseline only / in the run only.\n";
  return s;
}

json RegressionJson(const eval::RegressionResult& r, const EvalFolder& baseline,
                    const EvalFolder& run) {
  json metrics = json::array();
  for (const auto& m : r.metrics)
    metrics.push_back({{"name", m.name},
                       {"baseline", m.baseline},
                       {"run", m.run},
                       {"difference", m.difference},
                       {"ci", {m.ci.low, m.ci.high}},
                       {"p_worse", m.p_worse},
                       {"p_better", m.p_better},
                       {"p_worse_holm", m.p_worse_holm},
                       {"p_better_holm", m.p_better_holm},
                       {"objects_lost", m.objects_lost},
                       {"objects_gained", m.objects_gained},
                       {"p_mcnemar", m.p_mcnemar},
                       {"verdict", eval::VerdictName(m.verdict)}});
  return {{"schema", "rbpsim.regress"},
          {"schema_version", 1},
          {"failed", r.failed()},
          {"baseline", Describe(baseline)},
          {"run", Describe(run)},
          {"options",
           {{"confidence", r.options.confidence},
            {"min_effect", r.options.min_effect},
            {"resamples", r.options.resamples},
            {"bootstrap", r.options.bootstrap},
            {"seed", r.options.seed}}},
          {"num_images", r.num_images},
          {"num_objects", r.num_objects},
          {"metrics", metrics}};
}

bool LatencyCheck::failed() const {
  return max_ratio > 0 && std::isfinite(baseline_ms) && std::isfinite(run_ms) &&
         run_ms > max_ratio * baseline_ms;
}

std::string LatencyCheck::Text() const {
  auto ms = [](double v) {
    return std::isfinite(v) ? fmt::format("{:.2f} ms", v) : "not recorded";
  };
  std::string s =
      fmt::format("latency per object (median): baseline {}, run {}", ms(baseline_ms), ms(run_ms));
  if (std::isfinite(baseline_ms) && std::isfinite(run_ms) && baseline_ms > 0)
    s += fmt::format(" (x{:.2f})", run_ms / baseline_ms);
  if (max_ratio <= 0) return s + "; not gated (--max-latency-ratio)";
  return s + fmt::format("; {} at --max-latency-ratio {:g}", failed() ? "FAIL" : "ok", max_ratio);
}

LatencyCheck CheckLatency(const EvalFolder& baseline, const EvalFolder& run, double max_ratio) {
  auto median = [](const EvalFolder& f) {
    std::vector<double> v;
    for (const eval::Record& r : f.records)
      if (std::isfinite(r.latency_ms)) v.push_back(r.latency_ms);
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::sort(v.begin(), v.end());
    return eval::SortedQuantile(v, 0.5);
  };
  LatencyCheck c;
  c.baseline_ms = median(baseline);
  c.run_ms = median(run);
  c.max_ratio = max_ratio;
  if (max_ratio < 0) ThrowInputError("--max-latency-ratio must be >= 0 (got {})", max_ratio);
  // A gate asked for but not computable must not pass silently.
  if (max_ratio > 0)
    for (const EvalFolder* f : {&baseline, &run})
      if (!std::isfinite(f == &baseline ? c.baseline_ms : c.run_ms))
        ThrowInputError(
            "{}: --max-latency-ratio needs latency_ms in records.jsonl, and no record has one "
            "(written before rbpsim recorded latency? rerun its eval)",
            (f->dir / "records.jsonl").string());
  return c;
}

void WriteRegression(const fs::path& out, const eval::RegressionResult& result,
                     const EvalFolder& baseline, const EvalFolder& run,
                     const LatencyCheck& latency) {
  CheckReplaceableOutput(out, "regress.json");
  StagingDir staging(out);
  auto number = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json doc = RegressionJson(result, baseline, run);
  doc["latency"] = {{"baseline_ms_median", number(latency.baseline_ms)},
                    {"run_ms_median", number(latency.run_ms)},
                    {"max_ratio", latency.max_ratio},
                    {"failed", latency.failed()}};
  doc["compare"] = "compare/index.html";
  WriteFileAtomic(staging.staging() / "regress.json", doc.dump(2) + "\n");
  WriteFileAtomic(staging.staging() / "regress.md",
                  RegressionMarkdown(result, baseline, run) + "\n" + latency.Text() +
                      ".\n\nSide by side with 95 % intervals: [compare/index.html]"
                      "(compare/index.html).\n");
  // The comparison at the report's 95 %, so its intervals match the eval pages'.
  WriteCompareReport(std::vector<EvalFolder>{baseline, run}, staging.staging() / "compare");
  staging.Commit();
}

}  // namespace rbpsim::report
