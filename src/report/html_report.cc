#include "report/html_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <set>
#include <tuple>
#include <utility>

#include "core/category.h"
#include "core/error.h"
#include "eval/bootstrap_ci.h"
#include "eval/paired_tests.h"
#include "report/metrics_doc.h"
#include "report/metrics_json.h"
#include "report/records_io.h"
#include "report/svg_plot.h"
#include "report/sweep_axes.h"

namespace rbpsim::report {
namespace {

using json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// metrics.json "percent" keys and how the page names them.
const std::vector<std::pair<std::string, std::string>> kPercent = {
    {"IoU25", "IoU25"},      {"IoU50", "IoU50"},      {"IoU75", "IoU75"},
    {"IoU25_true", "IoU25"}, {"IoU50_true", "IoU50"}, {"IoU75_true", "IoU75"},
    {"5deg2cm", "5°2cm"},    {"5deg5cm", "5°5cm"},    {"10deg2cm", "10°2cm"},
    {"10deg5cm", "10°5cm"},  {"10deg10cm", "10°10cm"}};

std::string PercentTitle(const std::string& key) {
  if (key.rfind("IoU", 0) == 0)
    return key.size() > 5 ? key.substr(0, 5) + " (exact IoU)" : key + " (legacy NOCS IoU)";
  for (const auto& [k, name] : kPercent)
    if (k == key) return name;
  return key;
}

// Class colours (Tableau 10), by official category id; the mean is near-black.
constexpr const char* kClassColors[] = {"#4e79a7", "#f28e2b", "#59a14f",
                                        "#e15759", "#b07aa1", "#9c755f"};
constexpr const char* kMeanColor = "#111827";

std::string ClassColor(const std::string& name) {
  const int i = ClassOrder(name);
  return i < kNumCategories ? kClassColors[i] : "#9ca3af";
}

// ---------------------------------------------------------------------------
// 95 % intervals of the figures, from the records (bootstrap_ci.h): none when
// the page has no records.

using ApIntervals = std::array<eval::Interval, eval::kNumReported>;

int ReportedIndex(const std::string& key) {
  for (int k = 0; k < eval::kNumReported; ++k)
    if (key == eval::kReportedNames[k]) return k;
  return -1;
}

class Intervals {
 public:
  Intervals(const std::vector<eval::Record>* records, const HtmlReportOptions& options) {
    if (!records) return;
    bootstrap_.draws = options.bootstrap_draws;
    have_ = true;
    std::map<std::string, std::vector<eval::Record>> by_class;
    for (const eval::Record& r : *records) {
      by_class[std::string(CategoryName(r.category))].push_back(r);
      std::map<std::string, std::string> key = r.factors;
      for (const std::string& f : kPerObjectFactors) key.erase(f);
      by_cell_[key].push_back(r);
    }
    rows_["mean"] = eval::BootstrapApIntervals({*records}, bootstrap_);
    for (const auto& [name, rs] : by_class)
      rows_[name] = eval::BootstrapApIntervals({rs}, bootstrap_);
  }
  bool have() const { return have_; }
  /// A row of the accuracy table ("mean" or a class); null without records.
  const ApIntervals* Row(const std::string& name) const {
    const auto it = rows_.find(name);
    return it == rows_.end() ? nullptr : &it->second;
  }
  /// A point of a sweep plot: the mean over its cells, of one class or ("") all.
  ApIntervals Point(const SweepPoint& point, const std::string& class_name) const {
    std::vector<std::vector<eval::Record>> groups;
    for (const MetricsCell* cell : point.cells) {
      const auto it = by_cell_.find(cell->factors);
      if (it == by_cell_.end()) continue;
      std::vector<eval::Record> group;
      for (const eval::Record& r : it->second)
        if (class_name.empty() || CategoryName(r.category) == class_name) group.push_back(r);
      groups.push_back(std::move(group));
    }
    return eval::BootstrapApIntervals(groups, bootstrap_);
  }
  int draws() const { return bootstrap_.draws; }

 private:
  bool have_ = false;
  eval::BootstrapOptions bootstrap_;
  std::map<std::string, ApIntervals> rows_;
  std::map<std::map<std::string, std::string>, std::vector<eval::Record>> by_cell_;
};

// "70.1–79.3" under a figure; nothing when the interval is unknown.
std::string CiHtml(const eval::Interval& ci, double scale = 1.0) {
  if (!std::isfinite(ci.low) || !std::isfinite(ci.high)) return "";
  return fmt::format("<span class=\"ci\">{:.1f}–{:.1f}</span>", scale * ci.low, scale * ci.high);
}

// ---------------------------------------------------------------------------
// Sweep axes: which cells vary which factor, in the suite's order.

struct AxisInfo {
  const char* name;
  const char* title;
  const char* x_label;
};
constexpr AxisInfo kAxisInfo[] = {
    {"noise_level", "Depth-sensor noise", "sensor noise level (1 = the suite's sensor preset)"},
    {"occlusion", "Occlusion", "target visible fraction of the occluded object"},
    {"family", "Shape family", "shape-parameter family"},
    {"deform_strength", "Shape deformation", "A1 deformation strength (1 = training range)"},
    {"lid_angle_deg", "Laptop lid angle", "lid opening angle (degrees)"},
    {"mask_error", "Segmentation-mask errors", "mask error level (1 = the suite's detector)"},
};

AxisInfo DescribeAxis(const std::string& name) {
  for (const AxisInfo& a : kAxisInfo)
    if (name == a.name) return a;
  return {nullptr, nullptr, nullptr};
}

// Mean over the point's cells of one value of a row (the overall row when
// `class_name` is empty); NaN when no cell has that class.
template <typename Getter>
double CellMean(const SweepPoint& point, const std::string& class_name, Getter get) {
  double sum = 0;
  int n = 0;
  for (const MetricsCell* cell : point.cells) {
    const MetricsRow* row = class_name.empty() ? &cell->overall : nullptr;
    for (const MetricsRow& r : cell->per_class)
      if (!class_name.empty() && r.name == class_name) row = &r;
    if (row) sum += get(*row), ++n;
  }
  return n ? sum / n : kNaN;
}

// ---------------------------------------------------------------------------
// HTML pieces.

std::string Esc(std::string_view s) { return EscapeXml(s); }
std::string Pct(double v) { return fmt::format("{:.1f}", v); }
std::string Num(double v, int decimals) { return fmt::format("{:.{}f}", v, decimals); }
std::string Count(double v) { return FormatValue(v, 0); }

// A percentage cell shaded by its value (a light blue ramp reads as a heat map).
// `ci` (may be null) is its 95 % interval, shown small under it.
std::string ApCell(double v, const eval::Interval* ci = nullptr) {
  const double a = std::isfinite(v) ? std::clamp(v / 100.0, 0.0, 1.0) * 0.32 : 0.0;
  return fmt::format("<td class=\"num\" style=\"background:rgba(37,99,235,{:.3f})\">{}{}</td>", a,
                     Pct(v), ci ? CiHtml(*ci) : std::string());
}

// "n (p%)" with the Wilson 95 % interval of the rate under it.
std::string RateCell(double count, double total) {
  const double rate = total > 0 ? count / total : 0.0;
  const eval::Interval ci =
      eval::WilsonInterval(static_cast<int64_t>(count), static_cast<int64_t>(total), 0.95);
  return fmt::format("<td class=\"num\">{} ({}%){}</td>", Count(count), Pct(100 * rate),
                     CiHtml(ci, 100.0));
}

constexpr const char* kCss = R"css(
:root { color-scheme: light; }
* { box-sizing: border-box; }
body { margin: 0; background: #f4f5f7; color: #1f2937;
  font: 14px/1.5 -apple-system, BlinkMacSystemFont, "Segoe UI", Helvetica, Arial, sans-serif; }
main { max-width: 1250px; margin: 0 auto; padding: 28px 20px 40px; }
header { margin-bottom: 18px; }
h1 { font-size: 24px; margin: 0 0 2px; font-weight: 650; letter-spacing: -0.01em; }
h2 { font-size: 17px; margin: 0 0 10px; font-weight: 650; }
h3 { font-size: 15px; margin: 18px 0 4px; font-weight: 600; }
.subtitle { color: #6b7280; margin: 0; }
.card { background: #fff; border: 1px solid #e5e7eb; border-radius: 10px;
  padding: 18px 22px; margin: 0 0 18px; box-shadow: 0 1px 2px rgba(16,24,40,0.04); }
.facts { display: grid; grid-template-columns: repeat(auto-fill, minmax(180px, 1fr));
  gap: 10px 18px; margin: 0; }
.facts div { border-left: 3px solid #e5e7eb; padding-left: 10px; }
.facts dt { font-size: 11px; text-transform: uppercase; letter-spacing: 0.05em; color: #6b7280; }
.facts dd { margin: 0; font-size: 15px; font-weight: 600; font-variant-numeric: tabular-nums;
  overflow-wrap: anywhere; }
.note { color: #6b7280; font-size: 12.5px; margin: 6px 0 0; }
table { border-collapse: collapse; font-variant-numeric: tabular-nums; font-size: 13px;
  margin: 6px 0 4px; }
th, td { padding: 5px 9px; border-bottom: 1px solid #eef0f3; white-space: nowrap; }
thead th { font-weight: 600; color: #374151; border-bottom: 1px solid #d1d5db;
  text-align: right; }
thead tr.group th { text-align: center; color: #6b7280; font-weight: 500; font-size: 12px;
  border-bottom: 1px solid #e5e7eb; }
th.left, td.left { text-align: left; }
td.num { text-align: right; }
td .ci { display: block; font-size: 10.5px; line-height: 1.2; color: #6b7280; font-weight: 400; }
tr.mean td { font-weight: 650; border-bottom: 1px solid #d1d5db; }
.swatch { display: inline-block; width: 10px; height: 10px; border-radius: 2px;
  margin-right: 6px; vertical-align: -1px; }
.plot { overflow-x: auto; }
.plot svg { display: block; max-width: 100%; height: auto; }
.axis-block { border-top: 1px solid #eef0f3; padding-top: 6px; margin-top: 12px; }
.axis-block:first-of-type { border-top: none; margin-top: 0; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(320px, 1fr));
  gap: 14px; margin-top: 10px; }
.gallery figure { margin: 0; }
.gallery img { display: block; width: 100%; height: auto; border-radius: 6px;
  border: 1px solid #e5e7eb; }
.gallery figcaption { font-size: 12px; color: #4b5563; margin-top: 3px; }
code { font-family: ui-monospace, SFMono-Regular, Menlo, Consolas, monospace; font-size: 12.5px; }
footer { color: #9ca3af; font-size: 12px; text-align: center; margin-top: 10px; }
)css";

std::string Fact(const std::string& label, const std::string& value_html) {
  return fmt::format("<div><dt>{}</dt><dd>{}</dd></div>\n", Esc(label), value_html);
}

std::string TimingFact(const std::string& key, double value) {
  auto ends_with = [&](const std::string& suffix) {
    return key.size() > suffix.size() &&
           key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  std::string label = key, shown = FormatValue(value, 2);
  if (ends_with("_per_s")) {
    label = key.substr(0, key.size() - 6) + " per second";
    shown = FormatValue(value, 1);
  } else if (ends_with("_s")) {
    label = key.substr(0, key.size() - 2) + " time";
    shown = value < 1 ? FormatValue(1000 * value, value < 0.01 ? 2 : 0) + " ms"
                      : FormatValue(value, value < 10 ? 2 : 1) + " s";
  }
  std::replace(label.begin(), label.end(), '_', ' ');
  return Fact(label, Esc(shown));
}

std::string HeaderHtml(const MetricsDoc& doc, const std::vector<eval::Record>* records) {
  std::string o = "<header>\n";
  o += fmt::format("<h1>rbpsim evaluation report: {}</h1>\n", Esc(doc.suite));
  o += fmt::format(
      "<p class=\"subtitle\">estimator <strong>{}</strong> on suite "
      "<strong>{}</strong>, seed {}</p>\n",
      Esc(doc.estimator), Esc(doc.suite), Esc(doc.seed));
  o += "</header>\n<section class=\"card\">\n<h2>Run</h2>\n<dl class=\"facts\">\n";
  o += Fact("Suite", Esc(doc.suite));
  o += Fact("Seed", Esc(doc.seed));
  o += Fact("Estimator", Esc(doc.estimator));
  o += Fact("Commit", "<code>" + Esc(doc.commit) + "</code>");
  o += Fact("Frames", Esc(doc.num_frames));
  o += Fact("Objects", Count(doc.overall.objects));
  o += Fact("Predictions", Count(doc.overall.predictions));
  o += Fact("Failures", fmt::format("{} ({}%)", Count(doc.overall.failures),
                                    Pct(100 * doc.overall.failure_rate)));
  o += Fact("Classes", std::to_string(doc.per_class.size()));
  o += Fact("Sweep cells", std::to_string(doc.cells.size()));
  for (const auto& [key, value] : doc.timing) o += TimingFact(key, value);
  o += "</dl>\n";
  if (!records)
    o += "<p class=\"note\">No records (records.jsonl absent or empty): the error "
         "distributions and failure reasons are left out.</p>\n";
  o += "</section>\n";
  return o;
}

std::string ClassCell(const MetricsRow& row) {
  if (row.name == "mean") return "<td class=\"left\">mean over classes</td>";
  return fmt::format(
      "<td class=\"left\"><span class=\"swatch\" style=\"background:{}\"></span>"
      "{}</td>",
      ClassColor(row.name), Esc(row.name));
}

std::string AccuracyTable(const MetricsDoc& doc, const Intervals& intervals) {
  std::string o =
      "<table class=\"metrics\">\n<thead>\n<tr class=\"group\"><th></th><th colspan=\"2\">"
      "</th><th colspan=\"3\">3D IoU AP, legacy NOCS IoU</th><th colspan=\"3\">3D IoU AP, "
      "exact IoU</th><th colspan=\"5\">pose AP (matched at IoU 0.1)</th></tr>\n"
      "<tr><th class=\"left\">class</th><th>objects</th><th>failures</th>";
  for (const auto& [key, label] : kPercent) o += "<th>" + Esc(label) + "</th>";
  o += "</tr>\n</thead>\n<tbody>\n";
  std::vector<const MetricsRow*> rows = {&doc.overall};
  for (const MetricsRow& r : doc.per_class) rows.push_back(&r);
  for (const MetricsRow* r : rows) {
    o += fmt::format("<tr{}>", r->name == "mean" ? " class=\"mean\"" : "");
    o += ClassCell(*r);
    o += fmt::format("<td class=\"num\">{}</td>", Count(r->objects));
    o += RateCell(r->failures, r->objects);
    const ApIntervals* ci = intervals.Row(r->name);
    for (const auto& [key, label] : kPercent)
      o += ApCell(r->percent.at(key), ci ? &(*ci)[ReportedIndex(key)] : nullptr);
    o += "</tr>\n";
  }
  o += "</tbody>\n</table>\n";
  return o;
}

std::string ErrorTable(const MetricsDoc& doc) {
  std::string o =
      "<table class=\"errors\">\n<thead>\n<tr class=\"group\"><th></th><th></th>"
      "<th colspan=\"3\">rotation error (°)</th><th colspan=\"3\">translation error (cm)</th>"
      "<th colspan=\"3\">relative size error (%)</th></tr>\n"
      "<tr><th class=\"left\">class</th><th>predictions</th>";
  for (int i = 0; i < 3; ++i) o += "<th>mean</th><th>median</th><th>p90</th>";
  o += "</tr>\n</thead>\n<tbody>\n";
  std::vector<const MetricsRow*> rows = {&doc.overall};
  for (const MetricsRow& r : doc.per_class) rows.push_back(&r);
  for (const MetricsRow* r : rows) {
    o += fmt::format("<tr{}>", r->name == "mean" ? " class=\"mean\"" : "");
    o += r->name == "mean" ? "<td class=\"left\">all classes</td>" : ClassCell(*r);
    o += fmt::format("<td class=\"num\">{}</td>", Count(r->predictions));
    const std::tuple<MetricsStats, double, int> groups[] = {
        {r->rotation, 1.0, 2}, {r->translation, 1.0, 2}, {r->size, 100.0, 1}};
    for (const auto& [s, scale, decimals] : groups) {
      o +=
          fmt::format("<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>",
                      Num(s.mean * scale, decimals), Num(s.median * scale, decimals),
                      Num(s.p90 * scale, decimals));
    }
    o += "</tr>\n";
  }
  o += "</tbody>\n</table>\n";
  return o;
}

std::string MetricsSection(const MetricsDoc& doc, const Intervals& intervals, bool examples) {
  std::string o = "<section class=\"card\" id=\"accuracy\">\n<h2>Accuracy</h2>\n";
  o += AccuracyTable(doc, intervals);
  o += "<p class=\"note\">Average precision in percent, NOCS-style (VOC all-point AP over "
       "predictions ranked by score; the mean is over the classes present). Legacy IoU is the "
       "official NOCS <code>compute_3d_iou_new</code> number, kept for comparison with published "
       "tables; exact IoU is the oriented-box IoU. Pose APs count only pairs matched at legacy "
       "IoU 0.1, so failures lower the IoU APs but not the pose APs (as in the official "
       "evaluation). See <code>src/eval/README.md</code>.</p>\n";
  o += intervals.have()
           ? fmt::format(
                 "<p class=\"note\">Small numbers: 95 % intervals, percentile bootstrap over "
                 "frames ({} draws, the whole AP recomputed on each) for the APs, Wilson "
                 "score interval for the failure rate.</p>\n",
                 intervals.draws())
           : "<p class=\"note\">Small numbers: Wilson 95 % intervals of the failure rate; the "
             "APs' intervals need records.jsonl.</p>\n";
  o += "<h3>Errors</h3>\n" + ErrorTable(doc);
  o += "<p class=\"note\">Over the objects with a prediction; rotation error about the "
       "symmetry axis only for y-symmetric objects (bottle, bowl, can, mug with hidden "
       "handle).</p>\n";
  if (examples)
    o += "<p class=\"note\">The objects with the largest errors and a few fixed frames, drawn "
         "on the depth image: <a href=\"#worst-objects\">worst objects</a>, "
         "<a href=\"#examples\">example frames</a>.</p>\n";
  o += "</section>\n";
  return o;
}

std::vector<std::string> ClassesOnAxis(const SweepAxis& axis) {
  std::set<std::string> names;
  for (const SweepPoint& p : axis.points)
    for (const MetricsCell* c : p.cells)
      for (const MetricsRow& r : c->per_class) names.insert(r.name);
  std::vector<std::string> out(names.begin(), names.end());
  std::stable_sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
    return ClassOrder(a) < ClassOrder(b);
  });
  return out;
}

std::string AxisHtml(const SweepAxis& axis, const HtmlReportOptions& options,
                     const Intervals& intervals) {
  const AxisInfo info = DescribeAxis(axis.name);
  const std::string title = info.title ? info.title : axis.name;
  const std::string x_label = info.x_label ? info.x_label : axis.name;
  std::vector<double> xs;
  bool numeric = true;
  for (const SweepPoint& p : axis.points) {
    double v;
    numeric = numeric && ParseFactorNumber(p.value, &v);
    xs.push_back(v);
  }
  PlotAxis x_axis;
  x_axis.label = x_label;
  if (!numeric) {
    for (size_t i = 0; i < axis.points.size(); ++i) {
      xs[i] = static_cast<double>(i);
      x_axis.categories.push_back(PrettyFactorLabel(axis.points[i].value));
    }
  } else if (axis.points.size() == 1) {
    x_axis.min = xs[0] - 1;
    x_axis.max = xs[0] + 1;
  }
  const std::vector<std::string> classes = ClassesOnAxis(axis);
  // Intervals per class ("" = the class mean) and point.
  std::map<std::string, std::vector<ApIntervals>> point_ci;
  if (intervals.have())
    for (const std::string& c : [&] {
           std::vector<std::string> all = classes;
           all.push_back("");
           return all;
         }())
      for (const SweepPoint& p : axis.points) point_ci[c].push_back(intervals.Point(p, c));
  auto add_ci = [&](PlotSeries& s, const std::string& c, int k) {
    if (!point_ci.count(c) || k < 0) return;
    for (const ApIntervals& ci : point_ci[c]) {
      s.y_low.push_back(ci[k].low);
      s.y_high.push_back(ci[k].high);
    }
  };
  std::vector<PlotPanel> panels;
  for (const std::string& metric : options.sweep_metrics) {
    PlotPanel panel;
    panel.title = PercentTitle(metric);
    panel.x = x_axis;
    panel.y.label = "AP (%)";
    panel.y.min = 0;
    panel.y.max = 100;
    auto get = [&metric](const MetricsRow& r) { return r.percent.at(metric); };
    for (const std::string& c : classes) {
      PlotSeries s;
      s.name = c;
      s.color = ClassColor(c);
      s.width = 1.4;
      s.opacity = 0.6;
      s.x = xs;
      for (const SweepPoint& p : axis.points) s.y.push_back(CellMean(p, c, get));
      add_ci(s, c, ReportedIndex(metric));
      panel.series.push_back(std::move(s));
    }
    PlotSeries mean;
    mean.name = "mean over classes";
    mean.color = kMeanColor;
    mean.width = 2.8;
    mean.x = xs;
    for (const SweepPoint& p : axis.points) mean.y.push_back(CellMean(p, "", get));
    add_ci(mean, "", ReportedIndex(metric));
    mean.band = true;
    panel.series.push_back(std::move(mean));
    panels.push_back(std::move(panel));
  }
  PlotLayout layout;
  layout.panel_width = options.sweep_metrics.size() >= 3 ? 400 : 480;
  size_t max_cells = 0;
  for (const SweepPoint& p : axis.points) max_cells = std::max(max_cells, p.cells.size());

  std::string o = fmt::format(
      "<div class=\"axis-block\" id=\"axis-{}\">\n<h3>{} <code>{}</code>"
      "</h3>\n",
      Esc(axis.name), Esc(title), Esc(axis.name));
  o += "<div class=\"plot\">\n" + PlotSvg(panels, "Accuracy against " + axis.name, layout) +
       "</div>\n";
  if (max_cells > 1)
    o += fmt::format(
        "<p class=\"note\">Each point is the unweighted mean over the {} sweep cells "
        "that share this value (the other axes vary).</p>\n",
        max_cells);
  if (intervals.have())
    o += "<p class=\"note\">Shaded band (class mean) and bars (classes): 95 % intervals, "
         "bootstrap over each cell's frames.</p>\n";
  // The numbers behind the mean line.
  o += "<table class=\"axis\">\n<thead>\n<tr><th class=\"left\">" + Esc(axis.name) +
       "</th><th>objects</th><th>failures</th>";
  for (const std::string& metric : options.sweep_metrics)
    o += "<th>" + Esc(metric.rfind("IoU", 0) == 0 ? metric : PercentTitle(metric)) + "</th>";
  o += "<th>rot. median (°)</th><th>trans. median (cm)</th></tr>\n</thead>\n<tbody>\n";
  for (const SweepPoint& p : axis.points) {
    double objects = 0, failures = 0;
    for (const MetricsCell* c : p.cells) {
      objects += c->overall.objects;
      failures += c->overall.failures;
    }
    o += fmt::format("<tr><td class=\"left\">{}</td><td class=\"num\">{}</td>",
                     Esc(PrettyFactorLabel(p.value)), Count(objects));
    o += RateCell(failures, objects);
    const size_t index = static_cast<size_t>(&p - axis.points.data());
    for (const std::string& metric : options.sweep_metrics)
      o += ApCell(CellMean(p, "", [&metric](const MetricsRow& r) { return r.percent.at(metric); }),
                  point_ci.count("") ? &point_ci[""][index][ReportedIndex(metric)] : nullptr);
    o += fmt::format(
        "<td class=\"num\">{}</td><td class=\"num\">{}</td></tr>\n",
        Num(CellMean(p, "", [](const MetricsRow& r) { return r.rotation.median; }), 2),
        Num(CellMean(p, "", [](const MetricsRow& r) { return r.translation.median; }), 2));
  }
  o += "</tbody>\n</table>\n</div>\n";
  return o;
}

std::string SweepSection(const MetricsDoc& doc, const std::vector<eval::Record>* records,
                         const HtmlReportOptions& options, const Intervals& intervals) {
  std::string o = "<section class=\"card\" id=\"sweeps\">\n<h2>Robustness sweeps</h2>\n";
  const std::vector<SweepAxis> axes = FindSweepAxes(doc, records);
  if (axes.empty()) {
    o += "<p class=\"note\">This run has no sweep axes (metrics.json has no per-cell "
         "entries).</p>\n</section>\n";
    return o;
  }
  o += fmt::format(
      "<p class=\"note\">Accuracy against each swept factor, one line per class "
      "and the class mean (bold). {} axes, {} cells.</p>\n",
      axes.size(), doc.cells.size());
  for (const SweepAxis& axis : axes) o += AxisHtml(axis, options, intervals);
  o += "</section>\n";
  return o;
}

// AP curves of the overall metrics against the threshold grids (the NOCS-paper figure).
std::string CurvesSection(const MetricsDoc& doc) {
  if (!doc.has_curves) return "";
  auto series = [](const std::string& name, const std::string& color, double width,
                   const std::vector<double>& grid, const std::vector<double>& ap, double x_max,
                   double x_scale) {
    PlotSeries s;
    s.name = name;
    s.color = color;
    s.width = width;
    s.markers = false;
    for (size_t i = 0; i < grid.size(); ++i) {
      if (grid[i] * x_scale > x_max + 1e-9) continue;  // the 360° / 100 cm catch-all
      s.x.push_back(grid[i] * x_scale);
      s.y.push_back(100 * ap[i]);
    }
    return s;
  };
  struct Spec {
    const char* title;
    const char* x_label;
    const std::vector<double>* grid;
    std::vector<double> ApCurves::*curve;
    double x_max, x_scale;
  };
  const Spec specs[] = {
      {"AP vs 3D IoU threshold (exact IoU)", "IoU threshold (%)", &doc.grid_iou,
       &ApCurves::iou_true, 100, 100},
      {"AP vs rotation threshold", "rotation threshold (degrees)", &doc.grid_degree,
       &ApCurves::degree, 60, 1},
      {"AP vs translation threshold", "translation threshold (cm)", &doc.grid_shift,
       &ApCurves::shift, 10, 1},
  };
  std::vector<PlotPanel> panels;
  for (const Spec& spec : specs) {
    PlotPanel panel;
    panel.title = spec.title;
    panel.x.label = spec.x_label;
    panel.x.min = 0;
    panel.x.max = spec.x_max;
    panel.y.label = "AP (%)";
    panel.y.min = 0;
    panel.y.max = 100;
    for (const auto& [name, c] : doc.class_curves)
      panel.series.push_back(series(name, ClassColor(name), 1.4, *spec.grid, c.*(spec.curve),
                                    spec.x_max, spec.x_scale));
    std::stable_sort(panel.series.begin(), panel.series.end(),
                     [](const PlotSeries& a, const PlotSeries& b) {
                       return ClassOrder(a.name) < ClassOrder(b.name);
                     });
    panel.series.push_back(series("mean over classes", kMeanColor, 2.8, *spec.grid,
                                  doc.overall_curves.*(spec.curve), spec.x_max, spec.x_scale));
    panels.push_back(std::move(panel));
  }
  // The legacy IoU curve of the mean, dashed, for comparison with published figures.
  PlotSeries legacy = series("mean, legacy NOCS IoU", "#6b7280", 1.8, doc.grid_iou,
                             doc.overall_curves.iou_legacy, 100, 100);
  legacy.dashed = true;
  panels[0].series.push_back(std::move(legacy));
  panels[1].x_refs = {5, 10};
  panels[2].x_refs = {2, 5, 10};
  PlotLayout layout;
  std::string o = "<section class=\"card\" id=\"curves\">\n<h2>AP against thresholds</h2>\n";
  o += "<div class=\"plot\">\n" + PlotSvg(panels, "AP against thresholds", layout) + "</div>\n";
  o += "<p class=\"note\">Rotation curve at any translation, translation curve at any rotation "
       "(the official precise grids); dashed lines mark 5°/10° and 2/5/10 cm.</p>\n</section>\n";
  return o;
}

// Empirical CDF (percent of objects with error <= x), cut at x_max; exact steps for
// small sets, sampled on a fine grid for large ones (keeps the file small).
PlotSeries CdfSeries(std::vector<double> values, double x_max, const std::string& name,
                     const std::string& color, double width) {
  PlotSeries s;
  s.name = fmt::format("{} ({})", name, values.size());
  s.color = color;
  s.width = width;
  s.markers = false;
  std::sort(values.begin(), values.end());
  const double n = static_cast<double>(values.size());
  if (values.empty()) return s;
  if (values.size() <= 300) {
    s.step = true;
    s.x.push_back(0.0);
    s.y.push_back(0.0);
    for (size_t i = 0; i < values.size() && values[i] <= x_max; ++i) {
      s.x.push_back(values[i]);
      s.y.push_back(100.0 * (i + 1) / n);
    }
    s.x.push_back(x_max);
    s.y.push_back(s.y.back());
  } else {
    constexpr int kSamples = 300;
    for (int i = 0; i <= kSamples; ++i) {
      const double x = x_max * i / kSamples;
      const auto k = std::upper_bound(values.begin(), values.end(), x) - values.begin();
      s.x.push_back(x);
      s.y.push_back(100.0 * static_cast<double>(k) / n);
    }
  }
  return s;
}

double AutoMax(std::vector<double> values, double floor) {
  if (values.empty()) return floor;
  std::sort(values.begin(), values.end());
  const double p98 = values[static_cast<size_t>(0.98 * (values.size() - 1))];
  return std::max(floor, NiceTicks(0.0, std::max(p98 * 1.05, 1e-9)).back());
}

std::string DistributionSection(const std::vector<eval::Record>& records,
                                const HtmlReportOptions& options) {
  std::map<std::string, std::vector<double>> rot, trans;
  std::vector<double> all_rot, all_trans;
  std::map<std::string, int> failures;
  int num_failures = 0;
  for (const eval::Record& r : records) {
    if (!r.has_prediction) {
      ++failures[r.failure.empty() ? "(no reason given)" : r.failure];
      ++num_failures;
      continue;
    }
    const std::string name(CategoryName(r.category));
    rot[name].push_back(r.errors.rotation_deg);
    trans[name].push_back(r.errors.translation_cm);
    all_rot.push_back(r.errors.rotation_deg);
    all_trans.push_back(r.errors.translation_cm);
  }
  std::string o = "<section class=\"card\" id=\"distributions\">\n<h2>Error distributions</h2>\n";
  if (all_rot.empty()) {
    o += "<p class=\"note\">No object has a prediction.</p>\n";
  } else {
    const double rot_max = options.rotation_cdf_max_deg > 0
                               ? options.rotation_cdf_max_deg
                               : std::min(AutoMax(all_rot, 10.0), 180.0);
    const double trans_max = options.translation_cdf_max_cm > 0 ? options.translation_cdf_max_cm
                                                                : AutoMax(all_trans, 5.0);
    std::vector<PlotPanel> panels(2);
    panels[0].title = "Rotation error CDF";
    panels[0].x.label = "rotation error (degrees)";
    panels[0].x.min = 0;
    panels[0].x.max = rot_max;
    panels[0].x_refs = {5, 10};
    panels[1].title = "Translation error CDF";
    panels[1].x.label = "translation error (cm)";
    panels[1].x.min = 0;
    panels[1].x.max = trans_max;
    panels[1].x_refs = {2, 5, 10};
    for (PlotPanel& p : panels) {
      p.y.label = "objects with error ≤ x (%)";
      p.y.min = 0;
      p.y.max = 100;
    }
    std::vector<std::string> names;
    for (const auto& [name, v] : rot) names.push_back(name);
    std::stable_sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
      return ClassOrder(a) < ClassOrder(b);
    });
    for (const std::string& name : names) {
      panels[0].series.push_back(CdfSeries(rot[name], rot_max, name, ClassColor(name), 1.4));
      panels[1].series.push_back(CdfSeries(trans[name], trans_max, name, ClassColor(name), 1.4));
    }
    panels[0].series.push_back(CdfSeries(all_rot, rot_max, "all", kMeanColor, 2.6));
    panels[1].series.push_back(CdfSeries(all_trans, trans_max, "all", kMeanColor, 2.6));
    PlotLayout layout;
    layout.panel_width = 600;
    o += "<div class=\"plot\">\n" + PlotSvg(panels, "Error distributions", layout) + "</div>\n";
    o += fmt::format(
        "<p class=\"note\">Over the {} objects with a prediction (count per class "
        "in the legend); x axes end near the 98th percentile, dashed lines mark "
        "5°/10° and 2/5/10 cm.</p>\n",
        all_rot.size());
  }
  o += "<h3>Failures</h3>\n";
  if (failures.empty()) {
    o += "<p class=\"note\">Every object has a prediction.</p>\n";
  } else {
    std::vector<std::pair<std::string, int>> sorted(failures.begin(), failures.end());
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const auto& a, const auto& b) { return a.second > b.second; });
    o += "<table class=\"failures\">\n<thead>\n<tr><th class=\"left\">reason</th><th>objects</th>"
         "<th>share</th></tr>\n</thead>\n<tbody>\n";
    for (const auto& [reason, count] : sorted)
      o += fmt::format(
          "<tr><td class=\"left\">{}</td><td class=\"num\">{}</td>"
          "<td class=\"num\">{}%</td></tr>\n",
          Esc(reason), count, Pct(100.0 * count / num_failures));
    o += "</tbody>\n</table>\n";
  }
  o += "</section>\n";
  return o;
}

std::string ExampleId(const ExampleRef& e) {
  return e.instance < 0 ? fmt::format("example-{}", e.frame)
                        : fmt::format("example-{}-{}", e.frame, e.instance);
}

std::string ExampleCaption(const ExampleRef& e) {
  std::string o = fmt::format("frame {}", e.frame);
  if (e.instance >= 0) o += fmt::format(", {} (instance {})", e.category, e.instance);
  if (e.rotation_deg)
    o += fmt::format(": {}°, {} cm", FormatValue(*e.rotation_deg, 1),
                     FormatValue(e.translation_cm ? *e.translation_cm : kNaN, 1));
  return o;
}

// The worst objects (rows link to their frames) and the gallery.
std::string ExamplesSection(const std::vector<ExampleRef>& examples) {
  std::string o = "<section class=\"card\" id=\"examples\">\n<h2>Example frames</h2>\n";
  o += "<p class=\"note\">Sensor depth (near = yellow, far = blue, no measurement = grey) with "
       "the ground-truth boxes in <strong style=\"color:#16a34a\">green</strong> and the "
       "predictions in <strong style=\"color:#dc2626\">red</strong>; the object of interest is "
       "drawn thick. Click an image for full size.</p>\n";
  bool any_worst = false;
  for (const ExampleRef& e : examples) any_worst = any_worst || e.instance >= 0;
  if (any_worst) {
    o += "<h3 id=\"worst-objects\">Worst objects</h3>\n<table class=\"worst\">\n<thead>\n<tr>"
         "<th class=\"left\">by</th><th>frame</th><th class=\"left\">class</th><th>instance</th>"
         "<th>rotation error (°)</th><th>translation error (cm)</th><th class=\"left\">frame"
         "</th></tr>\n</thead>\n<tbody>\n";
    for (const ExampleRef& e : examples) {
      if (e.instance < 0) continue;
      o += fmt::format(
          "<tr><td class=\"left\">{}</td><td class=\"num\">{}</td><td class=\"left\">{}</td>"
          "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
          "<td class=\"left\"><a href=\"#{}\">view</a></td></tr>\n",
          Esc(e.why.substr(6)), e.frame, Esc(e.category), e.instance,
          e.rotation_deg ? FormatValue(*e.rotation_deg, 2) : "-",
          e.translation_cm ? FormatValue(*e.translation_cm, 2) : "-", ExampleId(e));
    }
    o += "</tbody>\n</table>\n";
  }
  o += "<div class=\"gallery\">\n";
  for (const ExampleRef& e : examples)
    o += fmt::format(
        "<figure id=\"{0}\"><a href=\"{1}\"><img src=\"{1}\" alt=\"{2}\" width=\"320\" "
        "height=\"240\"></a><figcaption><strong>{3}</strong> · {2}</figcaption></figure>\n",
        ExampleId(e), Esc(e.file), Esc(ExampleCaption(e)), Esc(e.why));
  o += "</div>\n</section>\n";
  return o;
}

}  // namespace

void HtmlReportOptions::Check() const {
  if (sweep_metrics.empty()) ThrowInputError("report: at least one sweep metric is needed");
  for (const std::string& m : sweep_metrics) {
    bool known = false;
    for (const auto& [key, label] : kPercent) known = known || key == m;
    if (!known) {
      std::string names;
      for (const auto& [key, label] : kPercent) names += (names.empty() ? "" : ", ") + key;
      ThrowInputError("report: unknown sweep metric \"{}\" (use one of {})", m, names);
    }
  }
  if (bootstrap_draws < 100)
    ThrowInputError("report: --bootstrap must be >= 100 (got {})", bootstrap_draws);
  if (!(rotation_cdf_max_deg >= 0) || !(translation_cdf_max_cm >= 0))
    ThrowInputError("report: CDF ranges must be >= 0 (got {}, {})", rotation_cdf_max_deg,
                    translation_cdf_max_cm);
}

std::string BuildHtmlReport(const json& metrics, const std::string& source,
                            const std::vector<eval::Record>* records,
                            const HtmlReportOptions& options,
                            const std::vector<ExampleRef>* examples) {
  options.Check();
  if (examples && examples->empty()) examples = nullptr;
  const MetricsDoc doc = ParseMetricsDoc(metrics, source);
  if (records && records->empty()) records = nullptr;
  std::string o =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  o += fmt::format("<title>rbpsim report: {} ({})</title>\n", Esc(doc.suite), Esc(doc.estimator));
  o += fmt::format("<style>{}</style>\n</head>\n<body>\n<main>\n", kCss);
  o += HeaderHtml(doc, records);
  const Intervals intervals(records, options);
  o += MetricsSection(doc, intervals, examples && !examples->empty());
  o += SweepSection(doc, records, options, intervals);
  o += CurvesSection(doc);
  if (records) o += DistributionSection(*records, options);
  if (examples) o += ExamplesSection(*examples);
  o += fmt::format(
      "<footer>Written by <code>rbpsim report</code> from metrics.json (schema "
      "rbpsim.metrics v{}){}.</footer>\n",
      kMetricsSchemaVersion,
      records ? fmt::format(" and records.jsonl ({} records)", records->size()) : std::string());
  o += "</main>\n</body>\n</html>\n";
  return o;
}

std::string_view ReportCss() { return kCss; }

void WriteHtmlReport(const fs::path& run_dir, const fs::path& out,
                     const HtmlReportOptions& options) {
  options.Check();
  const fs::path metrics_path = run_dir / "metrics.json";
  std::error_code ec;
  if (!fs::is_regular_file(metrics_path, ec))
    ThrowInputError("{}: missing (is {} an rbpsim eval run folder?)", metrics_path.string(),
                    run_dir.string());
  const json metrics = ReadMetricsJson(metrics_path);
  const fs::path records_path = run_dir / "records.jsonl";
  std::vector<eval::Record> records;
  const bool have_records = fs::exists(records_path, ec);
  if (have_records) records = ReadRecordsJsonl(records_path);
  const std::vector<ExampleRef> examples = ReadExamples(run_dir);
  const std::string html = BuildHtmlReport(metrics, metrics_path.string(),
                                           have_records ? &records : nullptr, options, &examples);
  WriteFileAtomic(out, html);
}

}  // namespace rbpsim::report
