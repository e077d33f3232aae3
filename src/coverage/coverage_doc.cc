#include "coverage/coverage_doc.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/category.h"
#include "core/error.h"
#include "coverage/trend.h"
#include "report/html_report.h"
#include "report/svg_plot.h"

namespace rbpsim::coverage {
namespace {

using nlohmann::json;

std::vector<double> Steps(double lo, double hi, double step) {
  std::vector<double> out;
  const int n = static_cast<int>(std::lround((hi - lo) / step));
  for (int i = 0; i <= n; ++i) out.push_back(lo + i * step);
  return out;
}

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

json Intervals(const std::vector<Interval>& v) {
  json out = json::array();
  for (const Interval& i : v) out.push_back({i.lo, i.hi});
  return out;
}

// Summary thresholds quoted in tables (the curves hold every threshold).
constexpr double kChamferAt[] = {0.01, 0.02};
constexpr double kBoxAt[] = {1.05, 1.10};
constexpr double kLidAt[] = {5.0, 10.0};

json ShapeEntryJson(const ShapeEntry& e) {
  const CategoryCoverage& r = e.result;
  json j;
  j["aug"] = e.aug;
  j["category"] = std::string(CategoryName(r.category));
  j["group"] = e.group_key;
  j["label"] = e.group_label;
  j["cells"] = e.cells;
  j["tests"] = r.chamfer.size();
  j["references"] = r.references;
  j["mmd"] = Mean(r.chamfer);
  j["median_chamfer"] = Median(r.chamfer);
  j["sampling_floor"] = r.sampling_floor;
  j["median_box_ratio"] = Median(r.box_ratio);
  json at = json::object();
  for (const double t : kChamferAt)
    at[fmt::format("chamfer<={:g}", t)] = ShareWithin(r.chamfer, {t})[0];
  for (const double t : kBoxAt)
    at[fmt::format("box_ratio<={:g}", t)] = ShareWithin(r.box_ratio, {t})[0];
  if (!r.lid_gap_deg.empty()) {
    j["median_lid_gap_deg"] = Median(r.lid_gap_deg);
    for (const double t : kLidAt)
      at[fmt::format("lid_gap_deg<={:g}", t)] = ShareWithin(r.lid_gap_deg, {t})[0];
    j["lid_gap_share"] = ShareWithin(r.lid_gap_deg, LidGapThresholds());
  }
  j["share_at"] = at;
  j["chamfer_share"] = ShareWithin(r.chamfer, ChamferThresholds());
  j["box_ratio_share"] = ShareWithin(r.box_ratio, BoxRatioThresholds());
  j["convergence"] = {{"references", r.prefixes}, {"mmd", r.mmd_at_prefix}};
  j["per_shape"] = {{"chamfer", r.chamfer},
                    {"nearest", r.nearest},
                    {"box_ratio", r.box_ratio},
                    {"lid_gap_deg", r.lid_gap_deg}};
  return j;
}

// Non-finite numbers (a crossing "beyond end") as null.
json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json TrendJson(const Trend& t) {
  json bins = json::array();
  for (const RateBin& b : t.bins)
    bins.push_back({{"x_lo", b.x_lo},
                    {"x_hi", b.x_hi},
                    {"x_mean", b.x_mean},
                    {"n", b.n},
                    {"passes", b.passes},
                    {"rate", b.rate},
                    {"lo", b.lo},
                    {"hi", b.hi}});
  return {{"n", t.n},
          {"passes", t.passes},
          {"clusters", t.clusters},
          {"intercept", t.fit.intercept},
          {"slope", t.fit.slope},
          {"converged", t.fit.converged},
          {"slope_interval", {t.slope_lo, t.slope_hi}},
          {"share_slope_negative", t.share_slope_negative},
          {"curve", {{"x", t.grid}, {"rate", t.rate}, {"lo", t.band_lo}, {"hi", t.band_hi}}},
          {"bins", bins}};
}

json AccuracyJson(const AccuracyRun& a) {
  json entries = json::array();
  for (const AccuracyEntry& e : a.entries) {
    entries.push_back({{"aug", e.aug},
                       {"category", e.category},
                       {"undetected", e.undetected},
                       {"trend", TrendJson(e.trend)},
                       {"per_object",
                        {{"chamfer", e.chamfer},
                         {"rotation_deg", e.rotation_deg},
                         {"translation_cm", e.translation_cm},
                         {"pass", e.pass},
                         {"frame", e.frame}}}});
  }
  return {
      {"estimator", a.estimator},
      {"metric", a.metric},
      {"records", a.records},
      {"trend_method",
       "logistic regression of per-object pass/fail on CD to the nearest training shape; band and "
       "slope "
       "interval: percentile cluster bootstrap over frames; bins: equal-count, Wilson intervals"},
      {"bootstrap", a.trend_options.bootstrap},
      {"confidence", a.trend_options.confidence},
      {"entries", entries}};
}

json PointJson(const BreakingPoint::Point& p) {
  return {{"value", p.value},   {"frames", p.frames}, {"objects", p.objects},
          {"metric", p.metric}, {"lo", p.lo},         {"hi", p.hi}};
}

json BreakingJson(const BreakingPoint& b) {
  json points = json::array();
  for (const auto& p : b.points) points.push_back(PointJson(p));
  json rounds = json::array();
  for (const auto& r : b.rounds)
    rounds.push_back({{"frames", r.frames},
                      {"found", r.found},
                      {"estimate", Finite(r.estimate)},
                      {"interval", {Finite(r.lo), Finite(r.hi)}}});
  json j = {{"axis", b.axis.name},
            {"label", b.axis.label},
            {"unit", b.axis.unit},
            {"categorical", b.axis.categorical},
            {"inside", b.axis.inside},
            {"end", b.axis.end},
            {"tolerance", b.axis.tolerance},
            {"metric", b.metric},
            {"drop", b.drop},
            {"baseline", PointJson(b.baseline)},
            {"target", b.target},
            {"points", points},
            {"found", b.found},
            {"estimate", Finite(b.estimate)},
            {"interval", {Finite(b.lo), Finite(b.hi)}},
            {"drop_at_end", b.drop_at_end},
            {"drop_at_end_interval", {b.drop_at_end_lo, b.drop_at_end_hi}},
            {"frames", b.frames},
            {"rounds", rounds},
            {"stop", b.stop}};
  if (b.axis.categorical) j["values"] = {b.axis.inside_label, b.axis.end_label};
  return j;
}

}  // namespace

std::vector<double> ChamferThresholds() { return Steps(0.0, 0.08, 0.001); }
std::vector<double> BoxRatioThresholds() { return Steps(1.0, 1.6, 0.005); }
std::vector<double> LidGapThresholds() { return Steps(0.0, 60.0, 0.5); }

json CoverageJson(const CoverageRun& run) {
  json doc;
  doc["schema"] = kSchema;
  doc["version"] = kSchemaVersion;
  doc["train_suite"] = run.train_suite;
  doc["test_suite"] = run.test_suite;
  doc["seed"] = run.seed;
  doc["references"] = run.references;
  doc["tests_per_group"] = run.tests_per_group;
  doc["sampling"] = {{"dense_points", run.sampling.dense_points},
                     {"query_points", run.sampling.query_points},
                     {"screen_points", run.sampling.screen_points},
                     {"floor_shapes", run.sampling.floor_shapes}};
  doc["thresholds"] = {{"chamfer", ChamferThresholds()},
                       {"box_ratio", BoxRatioThresholds()},
                       {"lid_gap_deg", LidGapThresholds()}};
  json shapes = json::array();
  for (const ShapeEntry& e : run.shapes) shapes.push_back(ShapeEntryJson(e));
  doc["shapes"] = shapes;
  json conditions = json::array();
  for (const AugmentationConditions& a : run.conditions) {
    json factors = json::array();
    for (const FactorCoverage& f : a.factors) {
      json cells = json::array();
      for (const FactorCell& c : f.cells)
        cells.push_back(
            {{"cells", c.cells}, {"ask", Intervals(c.ask)}, {"status", SupportName(c.status)}});
      factors.push_back({{"name", f.name},
                         {"unit", f.unit},
                         {"note", f.note},
                         {"train", Intervals(f.train)},
                         {"cells", cells},
                         {"flagged", f.Flagged()}});
    }
    conditions.push_back({{"aug", a.aug}, {"factors", factors}});
  }
  doc["conditions"] = conditions;
  json examples = json::array();
  for (const ExamplePair& e : run.examples)
    examples.push_back({{"aug", e.aug},
                        {"category", e.category},
                        {"group", e.group_label},
                        {"why", e.why},
                        {"test_index", e.test_index},
                        {"reference_index", e.reference_index},
                        {"chamfer", e.chamfer},
                        {"test_png", e.test_png},
                        {"reference_png", e.reference_png}});
  doc["examples"] = examples;
  if (run.accuracy) doc["accuracy"] = AccuracyJson(*run.accuracy);
  if (!run.breaking_points.empty()) {
    json bps = json::array();
    for (const BreakingPoint& b : run.breaking_points) bps.push_back(BreakingJson(b));
    doc["breaking_points"] = {{"estimator", run.estimator}, {"axes", bps}};
  }
  doc["timing_s"] = run.timing_s;
  return doc;
}

// ---------------------------------------------------------------------------
// The page.

namespace {

using report::EscapeXml;
using report::FormatValue;

const std::map<std::string, std::string> kAugColors = {
    {"none", "#9ca3af"}, {"linear", "#2563eb"}, {"nonlinear", "#dc2626"}};

std::string AugColor(const std::string& aug) {
  const auto it = kAugColors.find(aug);
  return it == kAugColors.end() ? "#333333" : it->second;
}

const json& Field(const json& j, const char* key) {
  if (!j.contains(key)) ThrowInputError("coverage.json: missing field \"{}\"", key);
  return j.at(key);
}

std::vector<double> Doubles(const json& j) {
  std::vector<double> out;
  for (const json& x : j) out.push_back(x.is_number() ? x.get<double>() : std::nan(""));
  return out;
}

std::string Ask(const json& intervals, const std::string& unit) {
  std::string out;
  for (const json& i : intervals) {
    const double lo = i[0].get<double>(), hi = i[1].get<double>();
    out += (out.empty() ? "" : " &cup; ") +
           (lo == hi ? FormatValue(lo, 3)
                     : "[" + FormatValue(lo, 3) + ", " + FormatValue(hi, 3) + "]");
  }
  return (out.empty() ? "&empty;" : out) +
         (unit.empty() || unit.size() > 3 ? "" : " " + EscapeXml(unit));
}

// One figure per test group: a panel per category, a line per augmentation.
std::string CurveFigure(const json& entries, const std::string& group, const char* share_key,
                        const std::vector<double>& x, const std::string& x_label, double x_ref) {
  std::vector<report::PlotPanel> panels;
  for (const Category c : kAllCategories) {
    report::PlotPanel p;
    p.title = std::string(CategoryName(c));
    p.x.label = x_label;
    p.x.min = x.front();
    p.x.max = x.back();
    p.y.label = "share of test shapes";
    p.y.min = 0;
    p.y.max = 1;
    if (x_ref > 0) p.x_refs = {x_ref};
    for (const json& e : entries) {
      if (e["group"] != group || e["category"] != CategoryName(c) || !e.contains(share_key))
        continue;
      report::PlotSeries s;
      s.name = "aug " + e["aug"].get<std::string>();
      s.color = AugColor(e["aug"].get<std::string>());
      s.x = x;
      s.y = Doubles(e[share_key]);
      s.markers = false;
      s.step = true;
      p.series.push_back(s);
    }
    if (!p.series.empty()) panels.push_back(p);
  }
  if (panels.empty()) return "";
  report::PlotLayout layout;
  layout.panel_width = 300;
  layout.panel_height = 220;
  return "<div class=\"plot\">" + report::PlotSvg(panels, x_label + " coverage, " + group, layout) +
         "</div>\n";
}

std::string ConvergenceFigure(const json& entries) {
  std::vector<report::PlotPanel> panels;
  std::set<std::string> seen;
  for (const Category c : kAllCategories) {
    report::PlotPanel p;
    p.title = std::string(CategoryName(c));
    p.x.label = "references K";
    p.y.label = "MMD (CD)";
    for (const json& e : entries) {
      if (e["category"] != CategoryName(c)) continue;
      report::PlotSeries s;
      s.name = e["label"].get<std::string>() + ", aug " + e["aug"].get<std::string>();
      s.color = AugColor(e["aug"].get<std::string>());
      s.opacity = 0.75;
      s.x = Doubles(e["convergence"]["references"]);
      s.y = Doubles(e["convergence"]["mmd"]);
      p.series.push_back(s);
    }
    if (!p.series.empty()) panels.push_back(p);
  }
  if (panels.empty()) return "";
  report::PlotLayout layout;
  layout.panel_width = 300;
  layout.panel_height = 220;
  layout.legend = false;
  return "<div class=\"plot\">" + report::PlotSvg(panels, "MMD against K", layout) + "</div>\n";
}

std::string StatusCell(const std::string& status) {
  const char* bg = status == "inside" ? "#dcfce7" : status == "below" ? "#fef3c7" : "#fee2e2";
  return fmt::format("<td class=\"left\" style=\"background:{}\">{}</td>", bg, EscapeXml(status));
}

// Vertical segments (x, lo) - (x, hi) as one series broken by NaNs.
report::PlotSeries Segments(const std::string& name, const std::string& color,
                            const std::vector<double>& x, const std::vector<double>& lo,
                            const std::vector<double>& hi) {
  report::PlotSeries s;
  s.name = name;
  s.color = color;
  s.markers = false;
  s.width = 1.2;
  for (size_t i = 0; i < x.size(); ++i) {
    s.x.insert(s.x.end(), {x[i], x[i], x[i]});
    s.y.insert(s.y.end(), {lo[i], hi[i], std::nan("")});
  }
  return s;
}

std::string IntervalText(const json& a, const json& b, int decimals) {
  // null: resamples that never fell to their target ("beyond end"; the low end on downward axes).
  auto f = [&](const json& v) {
    return v.is_null() ? std::string("beyond end") : FormatValue(v.get<double>(), decimals);
  };
  return "[" + f(a) + ", " + f(b) + "]";
}

std::string ExamplesSection(const json& examples) {
  if (examples.empty()) return "";
  std::string o =
      "<section class=\"card\">\n<h2>Example shapes</h2>\n<p class=\"note\">Each test shape (left) "
      "beside "
      "the nearest of the K training shapes under the augmentation (right), in the NOCS frame, "
      "coloured by "
      "NOCS coordinate, from one fixed view. Per category: the worst-covered test shape (largest "
      "CD) and "
      "the one at the median CD.</p>\n<div style=\"display:flex;flex-wrap:wrap;gap:12px\">\n";
  for (const json& e : examples) {
    o += fmt::format(
        "<figure style=\"margin:0;border:1px solid #e5e7eb;border-radius:6px;padding:6px\">"
        "<div style=\"display:flex;gap:4px\"><img src=\"{}\" width=\"140\" height=\"140\" "
        "alt=\"test shape\">"
        "<img src=\"{}\" width=\"140\" height=\"140\" alt=\"nearest training shape\"></div>"
        "<figcaption style=\"font-size:12px\"><b>{}</b>, {} ({}), aug {}<br>test #{} &rarr; "
        "training #{}, "
        "CD {}</figcaption></figure>\n",
        EscapeXml(e["test_png"].get<std::string>()),
        EscapeXml(e["reference_png"].get<std::string>()),
        EscapeXml(e["category"].get<std::string>()), EscapeXml(e["group"].get<std::string>()),
        EscapeXml(e["why"].get<std::string>()), EscapeXml(e["aug"].get<std::string>()),
        e["test_index"].get<int>(), e["reference_index"].get<int>(),
        FormatValue(e["chamfer"].get<double>(), 4));
  }
  return o + "</div>\n</section>\n";
}

std::string AccuracySection(const json& acc) {
  const std::string metric = acc["metric"];
  std::string o = fmt::format(
      "<section class=\"card\">\n<h2>Accuracy against coverage</h2>\n<p class=\"note\">Estimator "
      "<code>{}</code>, {} records. Per detected test object: its own shape's CD to the nearest "
      "training "
      "shape, and whether it passes {} (as one object). Trend: logistic regression of pass/fail on "
      "CD; band "
      "and slope interval: {:g} % percentile bootstrap over frames ({} resamples; objects of a "
      "frame are not "
      "independent); dots: equal-count bins with Wilson intervals. Undetected objects are left out "
      "(the "
      "detector's miss, not the estimator's).</p>\n",
      EscapeXml(acc["estimator"].get<std::string>()), acc["records"].get<int>(), EscapeXml(metric),
      100 * acc["confidence"].get<double>(), acc["bootstrap"].get<int>());
  std::vector<std::string> augs;
  for (const json& e : acc["entries"])
    if (std::find(augs.begin(), augs.end(), e["aug"].get<std::string>()) == augs.end())
      augs.push_back(e["aug"]);
  for (const std::string& aug : augs) {
    o += fmt::format(
        "<h3>aug {}</h3>\n<table>\n<thead><tr><th class=\"left\">class</th><th>objects</th>"
        "<th>undetected</th><th>pass rate</th><th>median CD</th><th>slope (per 0.01 CD)</th>"
        "<th>interval</th><th>P(slope &lt; 0)</th><th>fitted at min CD</th><th>fitted at max "
        "CD</th>"
        "</tr></thead>\n<tbody>\n",
        EscapeXml(aug));
    std::vector<report::PlotPanel> panels;
    for (const json& e : acc["entries"]) {
      if (e["aug"] != aug) continue;
      const json& t = e["trend"];
      const std::vector<double> cd = Doubles(e["per_object"]["chamfer"]);
      const std::vector<double> rate = Doubles(t["curve"]["rate"]);
      o += fmt::format(
          "<tr><td class=\"left\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td "
          "class=\"num\">{}%"
          "</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">[{}, {}]</td>"
          "<td class=\"num\">{}</td><td class=\"num\">{}%</td><td class=\"num\">{}%</td></tr>\n",
          EscapeXml(e["category"].get<std::string>()), t["n"].get<int>(),
          e["undetected"].get<int>(),
          FormatValue(100.0 * t["passes"].get<int>() / std::max(1, t["n"].get<int>()), 1),
          FormatValue(Median(cd), 4), FormatValue(0.01 * t["slope"].get<double>(), 2),
          FormatValue(0.01 * t["slope_interval"][0].get<double>(), 2),
          FormatValue(0.01 * t["slope_interval"][1].get<double>(), 2),
          FormatValue(t["share_slope_negative"].get<double>(), 3),
          FormatValue(100 * rate.front(), 1), FormatValue(100 * rate.back(), 1));
      report::PlotPanel p;
      p.title = e["category"].get<std::string>();
      p.x.label = "CD to nearest training shape";
      p.y.label = "P(pass " + metric + ")";
      p.y.min = 0;
      p.y.max = 1;
      const std::vector<double> gx = Doubles(t["curve"]["x"]);
      report::PlotSeries fit{"logistic fit", "#dc2626", gx, rate};
      fit.markers = false;
      fit.width = 2;
      report::PlotSeries lo{"bootstrap band", "#dc2626", gx, Doubles(t["curve"]["lo"])};
      lo.markers = false;
      lo.dashed = true;
      lo.width = 1;
      report::PlotSeries hi = lo;
      hi.name = "bootstrap band (upper)";
      hi.y = Doubles(t["curve"]["hi"]);
      std::vector<double> bx, by, blo, bhi;
      for (const json& b : t["bins"]) {
        bx.push_back(b["x_mean"].get<double>());
        by.push_back(b["rate"].get<double>());
        blo.push_back(b["lo"].get<double>());
        bhi.push_back(b["hi"].get<double>());
      }
      report::PlotSeries bins{"binned rate", "#2563eb", bx, by};
      bins.width = 0.01;
      p.series = {fit, lo, hi, bins, Segments("Wilson interval", "#2563eb", bx, blo, bhi)};
      panels.push_back(p);
    }
    o += "</tbody>\n</table>\n";
    report::PlotLayout layout;
    layout.panel_width = 300;
    layout.panel_height = 220;
    // Four panels per row, so each stays readable.
    for (size_t i = 0; i < panels.size(); i += 4) {
      const std::vector<report::PlotPanel> row(panels.begin() + i,
                                               panels.begin() + std::min(panels.size(), i + 4));
      layout.legend = i == 0;
      o += "<div class=\"plot\">" +
           report::PlotSvg(row, "pass rate against CD, aug " + aug, layout) + "</div>\n";
    }
  }
  return o + "</section>\n";
}

std::string BreakingSection(const json& bps) {
  std::string o = fmt::format(
      "<section class=\"card\">\n<h2>Breaking points</h2>\n<p class=\"note\">Estimator "
      "<code>{}</code>. For "
      "each axis: the factor value where the metric falls <em>drop</em> points below its value at "
      "a setting "
      "inside the training range, walking outward; interval: percentile bootstrap over frames. "
      "Frames were "
      "added near the crossing until the interval was at most the tolerance wide or the frame "
      "budget was "
      "spent (src/coverage/breaking_point.h).</p>\n<table>\n<thead><tr><th class=\"left\">axis</th>"
      "<th>baseline at</th><th>baseline</th><th>target</th><th>breaking point</th><th>interval</th>"
      "<th>drop at end</th><th>frames</th><th>rounds</th><th "
      "class=\"left\">stopped</th></tr></thead>\n<tbody>\n",
      EscapeXml(bps["estimator"].get<std::string>()));
  std::vector<report::PlotPanel> panels;
  for (const json& b : bps["axes"]) {
    const bool cat = b["categorical"].get<bool>();
    const json& base = b["baseline"];
    std::string at =
        cat ? b["values"][0].get<std::string>() : FormatValue(b["inside"].get<double>(), 3);
    std::string point =
        cat ? (b["found"].get<bool>() ? b["values"][1].get<std::string>() + " breaks"
                                      : "does not break")
            : (b["found"].get<bool>() ? FormatValue(b["estimate"].get<double>(), 3)
                                      : "beyond " + FormatValue(b["end"].get<double>(), 3));
    o += fmt::format(
        "<tr><td class=\"left\">{}</td><td class=\"num\">{}</td><td class=\"num\">{} [{}, {}]</td>"
        "<td class=\"num\">{}</td><td class=\"num\"><b>{}</b></td><td class=\"num\">{}</td>"
        "<td class=\"num\">{} [{}, {}]</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
        "<td class=\"left\">{}</td></tr>\n",
        EscapeXml(b["label"].get<std::string>()), EscapeXml(at),
        FormatValue(base["metric"].get<double>(), 1), FormatValue(base["lo"].get<double>(), 1),
        FormatValue(base["hi"].get<double>(), 1), FormatValue(b["target"].get<double>(), 1),
        EscapeXml(point), cat ? "" : IntervalText(b["interval"][0], b["interval"][1], 3),
        FormatValue(b["drop_at_end"].get<double>(), 1),
        FormatValue(b["drop_at_end_interval"][0].get<double>(), 1),
        FormatValue(b["drop_at_end_interval"][1].get<double>(), 1), b["frames"].get<int>(),
        b["rounds"].size(), EscapeXml(b["stop"].get<std::string>()));
    report::PlotPanel p;
    p.title = b["label"].get<std::string>();
    p.y.label = b["metric"].get<std::string>() + " (AP, %)";
    p.x.label =
        b["axis"].get<std::string>() + (cat ? "" : " (" + b["unit"].get<std::string>() + ")");
    std::vector<double> x, y, lo, hi;
    std::vector<const json*> pts = {&base};
    for (const json& q : b["points"]) pts.push_back(&q);
    for (const json* q : pts) {
      x.push_back(cat ? static_cast<double>(x.size()) : (*q)["value"].get<double>());
      y.push_back((*q)["metric"].get<double>());
      lo.push_back((*q)["lo"].get<double>());
      hi.push_back((*q)["hi"].get<double>());
    }
    if (cat)
      p.x.categories = {b["values"][0].get<std::string>(), b["values"][1].get<std::string>()};
    // By x for the line (the baseline may sit in the middle when searching downward).
    std::vector<size_t> order(x.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t c) { return x[a] < x[c]; });
    report::PlotSeries m{"metric", "#111827", {}, {}};
    for (const size_t i : order) {
      m.x.push_back(x[i]);
      m.y.push_back(y[i]);
    }
    const double x_min = m.x.front(), x_max = m.x.back();
    report::PlotSeries target{"target (baseline - drop)",
                              "#dc2626",
                              {x_min, x_max},
                              {b["target"].get<double>(), b["target"].get<double>()}};
    target.dashed = true;
    target.markers = false;
    p.series = {m, Segments("95% interval", "#6b7280", x, lo, hi), target};
    if (!cat) {
      for (const char* key : {"estimate"})
        if (!b[key].is_null() && b["found"].get<bool>()) p.x_refs.push_back(b[key].get<double>());
      for (const json& v : b["interval"])
        if (!v.is_null() && b["found"].get<bool>()) p.x_refs.push_back(v.get<double>());
    }
    panels.push_back(p);
  }
  o += "</tbody>\n</table>\n";
  report::PlotLayout layout;
  layout.panel_width = 300;
  layout.panel_height = 230;
  o += "<p class=\"note\">Dashed vertical lines: the breaking point and its interval.</p>\n";
  for (size_t i = 0; i < panels.size(); i += 4) {
    const std::vector<report::PlotPanel> row(panels.begin() + i,
                                             panels.begin() + std::min(panels.size(), i + 4));
    layout.legend = i == 0;
    o += "<div class=\"plot\">" + report::PlotSvg(row, "breaking points", layout) + "</div>\n";
  }
  o += "</section>\n";
  return o;
}

}  // namespace

std::string CoverageHtml(const json& doc) {
  if (Field(doc, "schema") != kSchema) ThrowInputError("coverage.json: schema is not {}", kSchema);
  const json& entries = Field(doc, "shapes");
  std::vector<std::string> groups, augs;
  std::map<std::string, std::string> labels;
  for (const json& e : entries) {
    const std::string g = e["group"], a = e["aug"];
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
    if (std::find(augs.begin(), augs.end(), a) == augs.end()) augs.push_back(a);
    labels.emplace(g, e["label"].get<std::string>());
  }
  std::string o =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<title>rbpsim coverage</title>\n";
  o += fmt::format("<style>{}</style>\n</head>\n<body>\n<main>\n", report::ReportCss());
  o += fmt::format(
      "<header><h1>Augmentation coverage</h1><p class=\"subtitle\">training suite <code>{}</code> "
      "against "
      "test suite <code>{}</code></p></header>\n",
      EscapeXml(Field(doc, "train_suite").get<std::string>()),
      EscapeXml(Field(doc, "test_suite").get<std::string>()));
  const json& sampling = Field(doc, "sampling");
  o += "<section class=\"card\">\n<h2>Run</h2>\n<dl class=\"facts\">\n";
  auto fact = [&](const std::string& k, const std::string& v) {
    o += fmt::format("<div><dt>{}</dt><dd>{}</dd></div>\n", EscapeXml(k), EscapeXml(v));
  };
  fact("seed", std::to_string(Field(doc, "seed").get<uint64_t>()));
  fact("references K", std::to_string(Field(doc, "references").get<int>()));
  fact("test shapes per group", std::to_string(Field(doc, "tests_per_group").get<int>()));
  fact("surface points (tree / queries)",
       fmt::format("{} / {}", sampling["dense_points"].get<int>(),
                   sampling["query_points"].get<int>()));
  fact("augmentations", fmt::format("{}", fmt::join(augs, ", ")));
  o += "</dl>\n<p class=\"note\">Distances in the NOCS frame (bbox centred, diagonal 1). CD = "
       "symmetric "
       "mean nearest-neighbour distance between surface samples; MMD = mean over test shapes of "
       "the CD to "
       "the nearest of K training shapes; box ratio = max over axes of the ratio of NOCS box "
       "extents to the "
       "closest training box (1 = same aspect). The sampling floor is the CD between two samplings "
       "of one "
       "shape: distances near it mean \"as close as this sampling can tell\".</p>\n</section>\n";

  // Summary table: one row per (group, category), MMD and share <= 0.02 per augmentation.
  o += "<section class=\"card\">\n<h2>Shape coverage</h2>\n<table>\n<thead>\n<tr "
       "class=\"group\"><th></th><th></th>";
  o += fmt::format(
      "<th colspan=\"{}\">MMD</th><th colspan=\"{}\">share CD &le; 0.02</th>"
      "<th colspan=\"{}\">share box ratio &le; 1.05</th><th></th></tr>\n",
      augs.size(), augs.size(), augs.size());
  o += "<tr><th class=\"left\">test shapes</th><th class=\"left\">class</th>";
  for (int k = 0; k < 3; ++k)
    for (const std::string& a : augs) o += "<th>" + EscapeXml(a) + "</th>";
  o += "<th>floor</th></tr>\n</thead>\n<tbody>\n";
  for (const std::string& g : groups) {
    for (const Category c : kAllCategories) {
      std::map<std::string, const json*> by_aug;
      for (const json& e : entries)
        if (e["group"] == g && e["category"] == CategoryName(c)) by_aug[e["aug"]] = &e;
      if (by_aug.empty()) continue;
      o += fmt::format("<tr><td class=\"left\">{}</td><td class=\"left\">{}</td>",
                       EscapeXml(labels[g]), CategoryName(c));
      double floor = 0;
      for (const char* what : {"mmd", "chamfer<=0.02", "box_ratio<=1.05"}) {
        for (const std::string& a : augs) {
          const auto it = by_aug.find(a);
          if (it == by_aug.end()) {
            o += "<td class=\"num\">-</td>";
            continue;
          }
          const json& e = *it->second;
          floor = e["sampling_floor"].get<double>();
          const double v = std::string(what) == "mmd" ? e["mmd"].get<double>()
                                                      : e["share_at"][what].get<double>();
          o += fmt::format("<td class=\"num\">{}</td>", std::string(what) == "mmd"
                                                            ? FormatValue(v, 4)
                                                            : FormatValue(100 * v, 1) + "%");
        }
      }
      o += fmt::format("<td class=\"num\">{}</td></tr>\n", FormatValue(floor, 4));
    }
  }
  o += "</tbody>\n</table>\n</section>\n";
  if (doc.contains("examples")) o += ExamplesSection(doc["examples"]);
  if (doc.contains("breaking_points")) o += BreakingSection(doc["breaking_points"]);
  if (doc.contains("accuracy")) o += AccuracySection(doc["accuracy"]);
  o += "<section class=\"card\">\n<h2>Coverage curves</h2>\n";
  for (const std::string& g : groups) {
    o += fmt::format("<div class=\"axis-block\"><h3>{}</h3>\n", EscapeXml(labels[g]));
    o += CurveFigure(entries, g, "chamfer_share", ChamferThresholds(), "CD threshold", 0.02);
    o += CurveFigure(entries, g, "box_ratio_share", BoxRatioThresholds(), "box ratio threshold",
                     1.05);
    o += CurveFigure(entries, g, "lid_gap_share", LidGapThresholds(), "lid angle gap (deg)", 0);
    o += "</div>\n";
  }
  o += "</section>\n";
  o +=
      "<section class=\"card\">\n<h2>Convergence in K</h2>\n<p class=\"note\">MMD over the test "
      "shapes when only the first K training shapes are searched; flat at the right end means K is "
      "large enough.</p>\n";
  o += ConvergenceFigure(entries);
  o += "</section>\n";

  // Conditions.
  for (const json& a : Field(doc, "conditions")) {
    o += fmt::format("<section class=\"card\">\n<h2>Conditions (aug {})</h2>\n",
                     EscapeXml(a["aug"].get<std::string>()));
    o += "<p class=\"note\">Training support against what each test cell asks; <em>below</em> = "
         "milder than "
         "anything training saw, <em>above</em> = harsher, <em>gap</em> = between supported "
         "ranges.</p>\n";
    o += "<table>\n<thead><tr><th class=\"left\">factor</th><th class=\"left\">training</th>"
         "<th class=\"left\">test asks</th><th class=\"left\">status</th><th class=\"left\">test "
         "cells</th>"
         "</tr></thead>\n<tbody>\n";
    for (const json& f : a["factors"]) {
      const std::string unit = f["unit"];
      bool first = true;
      for (const json& c : f["cells"]) {
        std::vector<std::string> cells = c["cells"];
        std::string list = fmt::format(
            "{}",
            fmt::join(cells.begin(), cells.begin() + std::min<size_t>(4, cells.size()), "; "));
        if (cells.size() > 4) list += fmt::format("; … {} more", cells.size() - 4);
        o += fmt::format(
            "<tr><td class=\"left\">{}</td><td class=\"left\">{}</td><td class=\"left\">{}</td>{}"
            "<td class=\"left\">{}</td></tr>\n",
            first ? "<code>" + EscapeXml(f["name"].get<std::string>()) + "</code>" : "",
            first ? Ask(f["train"], unit) : "", Ask(c["ask"], unit),
            StatusCell(c["status"].get<std::string>()), EscapeXml(list));
        first = false;
      }
    }
    o += "</tbody>\n</table>\n</section>\n";
  }
  o += fmt::format("<footer>Written by <code>rbpsim coverage</code> (schema {} v{}).</footer>\n",
                   kSchema, kSchemaVersion);
  o += "</main>\n</body>\n</html>\n";
  return o;
}

}  // namespace rbpsim::coverage
