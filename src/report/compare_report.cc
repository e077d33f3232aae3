#include "report/compare_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/category.h"
#include "core/error.h"
#include "core/rng.h"
#include "eval/bootstrap_ci.h"
#include "eval/paired_tests.h"
#include "eval/regression.h"
#include "report/html_report.h"
#include "report/svg_plot.h"

namespace rbpsim::report {
namespace {

using json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string RunString(const EvalFolder& f, const char* key) {
  if (!f.metrics.contains("run") || !f.metrics["run"].is_object() ||
      !f.metrics["run"].contains(key))
    return "?";
  const json& v = f.metrics["run"][key];
  return v.is_string() ? v.get<std::string>() : v.dump();
}

double MedianLatency(const std::vector<eval::Record>& records) {
  std::vector<double> v;
  for (const eval::Record& r : records)
    if (std::isfinite(r.latency_ms)) v.push_back(r.latency_ms);
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  return eval::SortedQuantile(v, 0.5);
}

// Newcombe (1998) method 10: the difference p2 - p1 of two independent
// proportions from their Wilson intervals.
eval::Interval NewcombeDifference(int64_t x1, int64_t n1, int64_t x2, int64_t n2, double conf) {
  const double p1 = n1 ? double(x1) / n1 : 0, p2 = n2 ? double(x2) / n2 : 0;
  const eval::Interval w1 = eval::WilsonInterval(x1, n1, conf),
                       w2 = eval::WilsonInterval(x2, n2, conf);
  const double d = p2 - p1;
  return {d - std::sqrt(std::pow(p2 - w2.low, 2) + std::pow(w1.high - p1, 2)),
          d + std::sqrt(std::pow(w2.high - p2, 2) + std::pow(p1 - w1.low, 2))};
}

struct Figure {
  double value = kNaN;
  eval::Interval ci{kNaN, kNaN};
};
struct Difference {
  double difference = kNaN;
  eval::Interval ci{kNaN, kNaN};
  double p = kNaN;  // NaN: not paired
  bool paired = false;
};

// Unpaired: independent bootstraps of both runs' images, interval of the difference.
std::array<Difference, eval::kNumReported> UnpairedDifferences(const std::vector<eval::Record>& a,
                                                               const std::vector<eval::Record>& b,
                                                               const CompareOptions& o) {
  const auto images_a = eval::MatchImages(a), images_b = eval::MatchImages(b);
  eval::ReportedApCalculator calc_a(images_a), calc_b(images_b);
  auto all = [](size_t n) {
    std::vector<int> s(n);
    for (size_t i = 0; i < n; ++i) s[i] = static_cast<int>(i);
    return s;
  };
  const auto value_a = calc_a(all(images_a.size())), value_b = calc_b(all(images_b.size()));
  std::array<std::vector<double>, eval::kNumReported> draws;
  std::vector<int> sa(images_a.size()), sb(images_b.size());
  for (int d = 0; d < o.bootstrap; ++d) {
    Rng ra = Rng::Derive(o.seed, {2, 0, static_cast<uint64_t>(d)});
    Rng rb = Rng::Derive(o.seed, {2, 1, static_cast<uint64_t>(d)});
    for (int& i : sa) i = static_cast<int>(ra.UniformInt(0, static_cast<int64_t>(sa.size()) - 1));
    for (int& i : sb) i = static_cast<int>(rb.UniformInt(0, static_cast<int64_t>(sb.size()) - 1));
    const auto da = calc_a(sa), db = calc_b(sb);
    for (int k = 0; k < eval::kNumReported; ++k)
      if (std::isfinite(da[k]) && std::isfinite(db[k])) draws[k].push_back(db[k] - da[k]);
  }
  const double tail = 0.5 * (1 - o.confidence);
  std::array<Difference, eval::kNumReported> out;
  for (int k = 0; k < eval::kNumReported; ++k) {
    out[k].difference = value_b[k] - value_a[k];
    if (draws[k].empty()) continue;
    std::sort(draws[k].begin(), draws[k].end());
    out[k].ci = {eval::SortedQuantile(draws[k], tail), eval::SortedQuantile(draws[k], 1 - tail)};
  }
  return out;
}

std::string Esc(const std::string& s) { return EscapeXml(s); }

// A link to the run's own page, relative to the comparison's folder ("-" when the
// folder has none, e.g. a committed baseline).
std::string ReportLink(const fs::path& run_dir, const fs::path& out_dir) {
  std::error_code ec;
  if (!fs::exists(run_dir / "index.html", ec)) return "-";
  const fs::path rel = fs::absolute(run_dir / "index.html")
                           .lexically_normal()
                           .lexically_relative(fs::absolute(out_dir).lexically_normal());
  return fmt::format("<a href=\"{}\">index.html</a>", EscapeXml(rel.string()));
}

std::string Signed(double v) { return std::isfinite(v) ? fmt::format("{:+.1f}", v) : "-"; }

std::string DiffCell(const Difference& d) {
  if (!std::isfinite(d.difference)) return "<td class=\"num\">-</td>";
  // Green/red only when the interval excludes 0.
  const char* tone = d.ci.low > 0 ? "up" : (d.ci.high < 0 ? "down" : "flat");
  std::string p =
      std::isfinite(d.p) ? fmt::format(", p {}", FormatValue(d.p, d.p < 0.01 ? 4 : 3)) : "";
  return fmt::format("<td class=\"num diff {}\">{}<span class=\"ci\">{}–{}{}</span></td>", tone,
                     Signed(d.difference), Signed(d.ci.low), Signed(d.ci.high), p);
}

std::string FigureCell(const Figure& f, double scale = 1.0) {
  if (!std::isfinite(f.value)) return "<td class=\"num\">-</td>";
  std::string ci = std::isfinite(f.ci.low) ? fmt::format("<span class=\"ci\">{:.1f}–{:.1f}</span>",
                                                         scale * f.ci.low, scale * f.ci.high)
                                           : "";
  return fmt::format("<td class=\"num\">{:.1f}{}</td>", scale * f.value, ci);
}

}  // namespace

void CompareOptions::Check() const {
  if (!(confidence > 0 && confidence < 1))
    ThrowInputError("--confidence must be in (0, 1) (got {})", confidence);
  if (bootstrap < 100 || resamples < 100)
    ThrowInputError("--bootstrap and --resamples must be >= 100 (got {}, {})", bootstrap,
                    resamples);
}

CompareResult CompareEvalFolders(const std::vector<EvalFolder>& runs, const CompareOptions& o,
                                 const fs::path& out_dir) {
  o.Check();
  if (runs.size() < 2) ThrowInputError("report --compare: give at least two eval folders");
  const size_t n = runs.size();
  // Labels: the estimator (and the folder name when two runs share an estimator).
  std::vector<std::string> labels;
  for (const EvalFolder& f : runs) {
    std::string label = RunString(f, "estimator");
    const std::string base = f.dir.filename().empty() ? f.dir.parent_path().filename().string()
                                                      : f.dir.filename().string();
    labels.push_back(label + " (" + base + ")");
  }
  std::vector<std::array<Figure, eval::kNumReported>> figures(n);
  std::vector<Figure> failure(n);
  std::vector<std::array<Difference, eval::kNumReported>> diffs(n);
  std::vector<Difference> failure_diff(n);
  eval::BootstrapOptions bo;
  bo.draws = o.bootstrap;
  bo.confidence = o.confidence;
  bo.seed = o.seed;
  auto counts = [](const std::vector<eval::Record>& rs) {
    int64_t f = 0;
    for (const eval::Record& r : rs) f += !r.has_prediction;
    return std::pair<int64_t, int64_t>{f, static_cast<int64_t>(rs.size())};
  };
  for (size_t i = 0; i < n; ++i) {
    const auto values = eval::ReportedValues(eval::Summarize(runs[i].records).mean);
    const auto ci = eval::BootstrapApIntervals({runs[i].records}, bo);
    for (int k = 0; k < eval::kNumReported; ++k) figures[i][k] = {values[k], ci[k]};
    const auto [f, total] = counts(runs[i].records);
    failure[i] = {total ? double(f) / total : kNaN, eval::WilsonInterval(f, total, o.confidence)};
    if (i == 0) continue;
    bool paired = true;
    try {
      eval::CheckPaired(runs[0].records, runs[i].records);
    } catch (const InputError&) {
      paired = false;
    }
    if (paired) {
      eval::RegressionOptions ro;
      ro.confidence = o.confidence;
      ro.min_effect = 0;
      ro.resamples = o.resamples;
      ro.bootstrap = o.bootstrap;
      ro.seed = o.seed;
      const eval::RegressionResult r = eval::CompareRuns(runs[0].records, runs[i].records, ro);
      for (int k = 0; k < eval::kNumReported; ++k) {
        const eval::MetricComparison& m = r.metrics[k];
        diffs[i][k] = {m.difference, m.ci, std::min(1.0, 2 * std::min(m.p_worse, m.p_better)),
                       true};
      }
    } else {
      diffs[i] = UnpairedDifferences(runs[0].records, runs[i].records, o);
    }
    const auto [f0, t0] = counts(runs[0].records);
    const eval::Interval nd = NewcombeDifference(f0, t0, f, total, o.confidence);
    failure_diff[i] = {failure[i].value - failure[0].value, nd, kNaN, paired};
  }

  // compare.json
  json j = {{"schema", "rbpsim.compare"}, {"schema_version", 1}, {"confidence", o.confidence}};
  json jruns = json::array();
  for (size_t i = 0; i < n; ++i) {
    const auto [f, total] = counts(runs[i].records);
    const double latency = MedianLatency(runs[i].records);
    jruns.push_back(
        {{"dir", runs[i].dir.string()},
         {"label", labels[i]},
         {"suite", RunString(runs[i], "suite")},
         {"seed", RunString(runs[i], "seed")},
         {"estimator", RunString(runs[i], "estimator")},
         {"objects", total},
         {"failures", f},
         {"latency_ms_median", std::isfinite(latency) ? json(latency) : json(nullptr)}});
  }
  j["runs"] = jruns;
  auto ci_json = [](const eval::Interval& c) {
    return std::isfinite(c.low) ? json::array({c.low, c.high}) : json(nullptr);
  };
  json metrics = json::array();
  for (int k = 0; k <= eval::kNumReported; ++k) {
    const bool fr = k == eval::kNumReported;
    json values = json::array(), differences = json::array();
    for (size_t i = 0; i < n; ++i) {
      const Figure& f = fr ? failure[i] : figures[i][k];
      const double scale = fr ? 100.0 : 1.0;
      values.push_back(
          {{"value", scale * f.value}, {"ci", ci_json({scale * f.ci.low, scale * f.ci.high})}});
      if (i == 0) {
        differences.push_back(nullptr);
        continue;
      }
      const Difference& d = fr ? failure_diff[i] : diffs[i][k];
      differences.push_back({{"difference", scale * d.difference},
                             {"ci", ci_json({scale * d.ci.low, scale * d.ci.high})},
                             {"p", std::isfinite(d.p) ? json(d.p) : json(nullptr)},
                             {"paired", d.paired}});
    }
    metrics.push_back({{"name", fr ? "failure_rate" : eval::kReportedNames[k]},
                       {"values", values},
                       {"differences", differences}});
  }
  j["metrics"] = metrics;

  // index.html
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<title>rbpsim comparison</title>\n";
  h += fmt::format(
      "<style>{}\ntd.diff.up {{ color: #15803d; font-weight: 600; }}\n"
      "td.diff.down {{ color: #b91c1c; font-weight: 600; }}\n</style>\n",
      ReportCss());
  h += "</head>\n<body>\n<main>\n<header>\n<h1>rbpsim comparison</h1>\n";
  h += fmt::format("<p class=\"subtitle\">{} runs; differences against <strong>{}</strong></p>\n",
                   n, Esc(labels[0]));
  h += "</header>\n<section class=\"card\">\n<h2>Runs</h2>\n<table>\n<thead>\n<tr><th "
       "class=\"left\">"
       "run</th><th class=\"left\">folder</th><th class=\"left\">suite</th><th>seed</th>"
       "<th>objects</th><th>latency per object (median)</th><th class=\"left\">report</th></tr>\n"
       "</thead>\n<tbody>\n";
  for (size_t i = 0; i < n; ++i) {
    const double latency = MedianLatency(runs[i].records);
    h += fmt::format(
        "<tr><td class=\"left\">{}{}</td><td class=\"left\"><code>{}</code></td>"
        "<td class=\"left\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
        "<td class=\"num\">{}</td><td class=\"left\">{}</td></tr>\n",
        Esc(labels[i]), i == 0 ? " <em>(reference)</em>" : "", Esc(runs[i].dir.string()),
        Esc(RunString(runs[i], "suite")), Esc(RunString(runs[i], "seed")), runs[i].records.size(),
        std::isfinite(latency) ? FormatValue(latency, 2) + " ms" : std::string("-"),
        ReportLink(runs[i].dir, out_dir));
  }
  h += "</tbody>\n</table>\n</section>\n";
  h += "<section class=\"card\" id=\"metrics\">\n<h2>Metrics</h2>\n<table class=\"compare\">\n"
       "<thead>\n<tr><th class=\"left\">metric</th>";
  for (size_t i = 0; i < n; ++i) h += "<th>" + Esc(labels[i]) + "</th>";
  for (size_t i = 1; i < n; ++i) h += "<th>" + Esc(labels[i]) + " − reference</th>";
  h += "</tr>\n</thead>\n<tbody>\n";
  for (int k = 0; k <= eval::kNumReported; ++k) {
    const bool fr = k == eval::kNumReported;
    h += fmt::format("<tr><td class=\"left\">{}</td>",
                     fr ? "failure rate (%)" : Esc(eval::kReportedNames[k]));
    for (size_t i = 0; i < n; ++i) h += FigureCell(fr ? failure[i] : figures[i][k], fr ? 100 : 1);
    for (size_t i = 1; i < n; ++i) {
      Difference d = fr ? failure_diff[i] : diffs[i][k];
      if (fr) {
        d.difference *= 100;
        d.ci.low *= 100;
        d.ci.high *= 100;
      }
      h += DiffCell(d);
    }
    h += "</tr>\n";
  }
  h += "</tbody>\n</table>\n";
  bool any_paired = false, any_unpaired = false;
  for (size_t i = 1; i < n; ++i) (diffs[i][0].paired ? any_paired : any_unpaired) = true;
  h += fmt::format(
      "<p class=\"note\">AP in percent (NOCS-style, mean over classes), differences in points. "
      "Small numbers: {:g} % intervals. Each run's figure: percentile bootstrap over its frames "
      "({} draws); failure rate: Wilson. {}{}Failure-rate differences: Newcombe's hybrid score "
      "interval. Green / red: the interval excludes 0.</p>\n",
      100 * o.confidence, o.bootstrap,
      any_paired ? fmt::format("Runs of the same objects as the reference: paired bootstrap over "
                               "frames and a two-sided paired randomization p ({} draws). ",
                               o.resamples)
                 : "",
      any_unpaired ? "Runs of other frames: independent bootstraps, no p-value. " : "");
  h += "</section>\n<footer>Written by <code>rbpsim report --compare</code>.</footer>\n"
       "</main>\n</body>\n</html>\n";
  return {j, h};
}

void WriteCompareReport(const std::vector<EvalFolder>& runs, const fs::path& out,
                        const CompareOptions& options) {
  CheckReplaceableOutput(out, "compare.json");
  const CompareResult r = CompareEvalFolders(runs, options, out);
  StagingDir staging(out);
  WriteFileAtomic(staging.staging() / "compare.json", r.json.dump(1) + "\n");
  WriteFileAtomic(staging.staging() / "index.html", r.html);
  staging.Commit();
}

void WriteCompareReport(const std::vector<fs::path>& dirs, const fs::path& out,
                        const CompareOptions& options) {
  options.Check();
  if (dirs.size() < 2) ThrowInputError("report --compare: give at least two eval folders");
  CheckReplaceableOutput(out, "compare.json");
  std::vector<EvalFolder> runs;
  for (const fs::path& d : dirs) runs.push_back(ReadEvalFolder(d));
  WriteCompareReport(runs, out, options);
}

}  // namespace rbpsim::report
