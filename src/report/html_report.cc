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

#include "core/error.h"
#include "report/metrics_json.h"
#include "report/records_io.h"
#include "report/svg_plot.h"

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
constexpr const char* kClassNames[] = {"bottle", "bowl", "camera", "can", "laptop", "mug"};
constexpr const char* kClassColors[] = {"#4e79a7", "#f28e2b", "#59a14f",
                                        "#e15759", "#b07aa1", "#9c755f"};
constexpr const char* kMeanColor = "#111827";

std::string ClassColor(const std::string& name) {
  for (int i = 0; i < 6; ++i)
    if (name == kClassNames[i]) return kClassColors[i];
  return "#9ca3af";
}
int ClassOrder(const std::string& name) {
  for (int i = 0; i < 6; ++i)
    if (name == kClassNames[i]) return i;
  return 6;
}

// ---------------------------------------------------------------------------
// metrics.json, read into plain structs with "file: path: what" errors.

class Fields {
 public:
  explicit Fields(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    ThrowInputError("{}: {}: {}", source_, path, what);
  }
  const json& Get(const json& j, const std::string& key, const std::string& path) const {
    if (!j.is_object()) Fail(path, "must be an object");
    auto it = j.find(key);
    if (it == j.end()) Fail(Join(path, key), "missing");
    return *it;
  }
  const json& Object(const json& j, const std::string& key, const std::string& path) const {
    const json& v = Get(j, key, path);
    if (!v.is_object()) Fail(Join(path, key), "must be an object");
    return v;
  }
  double Number(const json& j, const std::string& key, const std::string& path) const {
    const json& v = Get(j, key, path);
    if (!v.is_number()) Fail(Join(path, key), "must be a number");
    return v.get<double>();
  }
  // A string, or a number shown as written.
  std::string Text(const json& j, const std::string& key, const std::string& path) const {
    const json& v = Get(j, key, path);
    if (v.is_string()) return v.get<std::string>();
    if (v.is_number()) return v.dump();
    Fail(Join(path, key), "must be a string or a number");
  }
  std::vector<double> Numbers(const json& j, const std::string& key,
                              const std::string& path) const {
    const json& v = Get(j, key, path);
    if (!v.is_array()) Fail(Join(path, key), "must be an array of numbers");
    std::vector<double> out;
    for (const json& x : v) {
      if (!x.is_number()) Fail(Join(path, key), "must be an array of numbers");
      out.push_back(x.get<double>());
    }
    return out;
  }
  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string source_;
};

struct Stats {
  double count = 0, mean = 0, median = 0, p90 = 0;
};

struct Row {
  std::string name;  ///< "mean" or a class name
  double objects = 0, predictions = 0, failures = 0, failure_rate = 0;
  std::map<std::string, double> percent;
  Stats rotation, translation, size;
};

struct Curves {
  std::vector<double> iou_legacy, iou_true, degree, shift;
};

struct Cell {
  std::map<std::string, std::string> factors;
  Row overall;
  std::vector<Row> per_class;
};

struct Doc {
  std::string suite, seed, estimator, commit, num_frames;
  std::vector<std::pair<std::string, double>> timing;
  Row overall;
  std::vector<Row> per_class;
  std::vector<double> grid_iou, grid_degree, grid_shift;
  bool has_curves = false;
  Curves overall_curves;
  std::map<std::string, Curves> class_curves;
  std::vector<Cell> cells;
};

Stats ParseStats(const Fields& f, const json& j, const std::string& path) {
  return {f.Number(j, "count", path), f.Number(j, "mean", path), f.Number(j, "median", path),
          f.Number(j, "p90", path)};
}

Row ParseRow(const Fields& f, const json& j, const std::string& name, const std::string& path) {
  Row r;
  r.name = name;
  const std::string counts_path = Fields::Join(path, "counts");
  const json& counts = f.Object(j, "counts", path);
  r.objects = f.Number(counts, "objects", counts_path);
  r.predictions = f.Number(counts, "predictions", counts_path);
  r.failures = f.Number(counts, "failures", counts_path);
  r.failure_rate = f.Number(counts, "failure_rate", counts_path);
  const std::string percent_path = Fields::Join(path, "percent");
  const json& percent = f.Object(j, "percent", path);
  for (const auto& [key, label] : kPercent) r.percent[key] = f.Number(percent, key, percent_path);
  const std::string errors_path = Fields::Join(path, "errors");
  const json& errors = f.Object(j, "errors", path);
  r.rotation = ParseStats(f, f.Object(errors, "rotation_deg", errors_path),
                          Fields::Join(errors_path, "rotation_deg"));
  r.translation = ParseStats(f, f.Object(errors, "translation_cm", errors_path),
                             Fields::Join(errors_path, "translation_cm"));
  r.size = ParseStats(f, f.Object(errors, "size_rel", errors_path),
                      Fields::Join(errors_path, "size_rel"));
  return r;
}

std::vector<Row> ParseClasses(const Fields& f, const json& j, const std::string& path) {
  std::vector<Row> rows;
  for (const auto& [name, m] : j.items())
    rows.push_back(ParseRow(f, m, name, Fields::Join(path, name)));
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    return ClassOrder(a.name) < ClassOrder(b.name);
  });
  return rows;
}

// Curves are optional as a whole; when present they must match the grids.
bool ParseCurves(const Fields& f, const json& m, const std::string& path, const Doc& doc,
                 Curves* out) {
  if (!m.contains("curves")) return false;
  const std::string p = Fields::Join(path, "curves");
  const json& c = f.Object(m, "curves", path);
  out->iou_legacy = f.Numbers(c, "ap_iou_legacy", p);
  out->iou_true = f.Numbers(c, "ap_iou_true", p);
  out->degree = f.Numbers(c, "ap_degree", p);
  out->shift = f.Numbers(c, "ap_shift", p);
  auto check = [&](const std::vector<double>& v, const std::vector<double>& grid, const char* name,
                   const char* grid_name) {
    if (v.size() != grid.size())
      f.Fail(Fields::Join(p, name),
             fmt::format("has {} values but grids.{} has {}", v.size(), grid_name, grid.size()));
  };
  check(out->iou_legacy, doc.grid_iou, "ap_iou_legacy", "iou");
  check(out->iou_true, doc.grid_iou, "ap_iou_true", "iou");
  check(out->degree, doc.grid_degree, "ap_degree", "degree");
  check(out->shift, doc.grid_shift, "ap_shift", "shift_cm");
  return true;
}

Doc ParseDoc(const json& j, const std::string& source) {
  const Fields f(source);
  if (!j.is_object()) f.Fail("(top level)", "must be an object");
  Doc doc;
  const json& run = f.Object(j, "run", "");
  doc.suite = f.Text(run, "suite", "run");
  doc.seed = f.Text(run, "seed", "run");
  doc.estimator = f.Text(run, "estimator", "run");
  doc.commit = f.Text(run, "commit", "run");
  doc.num_frames = f.Text(run, "num_frames", "run");
  if (run.contains("timing")) {
    for (const auto& [key, value] : f.Object(run, "timing", "run").items()) {
      if (!value.is_number()) f.Fail("run.timing." + key, "must be a number");
      doc.timing.emplace_back(key, value.get<double>());
    }
  }
  doc.overall = ParseRow(f, f.Object(j, "overall", ""), "mean", "overall");
  doc.per_class = ParseClasses(f, f.Object(j, "per_class", ""), "per_class");
  if (j.contains("grids")) {
    const json& grids = f.Object(j, "grids", "");
    doc.grid_iou = f.Numbers(grids, "iou", "grids");
    doc.grid_degree = f.Numbers(grids, "degree", "grids");
    doc.grid_shift = f.Numbers(grids, "shift_cm", "grids");
    doc.has_curves = ParseCurves(f, j["overall"], "overall", doc, &doc.overall_curves);
    for (const Row& row : doc.per_class) {
      Curves c;
      if (ParseCurves(f, j["per_class"][row.name], "per_class." + row.name, doc, &c))
        doc.class_curves[row.name] = std::move(c);
    }
  }
  if (j.contains("per_cell")) {
    for (const auto& [key, cell_json] : f.Object(j, "per_cell", "").items()) {
      const std::string path = "per_cell." + key;
      Cell cell;
      for (const auto& [name, value] : f.Object(cell_json, "factors", path).items()) {
        if (!value.is_string()) f.Fail(path + ".factors." + name, "must be a string");
        cell.factors[name] = value.get<std::string>();
      }
      cell.overall = ParseRow(f, f.Object(cell_json, "overall", path), "mean", path + ".overall");
      cell.per_class = ParseClasses(f, f.Object(cell_json, "per_class", path), path + ".per_class");
      doc.cells.push_back(std::move(cell));
    }
  }
  return doc;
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

bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(*value);
}

// Fallback order without records: numbers and "lo:hi" ranges by value, words first.
double SortKey(const std::string& label) {
  double v;
  if (ParseNumber(label, &v)) return v;
  const size_t colon = label.find(':');
  double lo, hi;
  if (colon != std::string::npos && ParseNumber(label.substr(0, colon), &lo) &&
      ParseNumber(label.substr(colon + 1), &hi))
    return 0.5 * (lo + hi);
  return -std::numeric_limits<double>::infinity();
}

std::string PrettyLabel(const std::string& label) {
  const size_t colon = label.find(':');
  double lo, hi;
  if (colon != std::string::npos && ParseNumber(label.substr(0, colon), &lo) &&
      ParseNumber(label.substr(colon + 1), &hi))
    return label.substr(0, colon) + "–" + label.substr(colon + 1);
  return label;
}

struct AxisPoint {
  std::string value;
  std::vector<const Cell*> cells;
};

struct SweepAxis {
  std::string name;
  std::vector<AxisPoint> points;
};

// A cell belongs to axis `name` when it has the factor and, in `each` sweeps
// (factor "axis"), when it is that axis's cell.
bool CellOnAxis(const std::map<std::string, std::string>& factors, const std::string& name) {
  auto it = factors.find(name);
  if (it == factors.end()) return false;
  auto axis = factors.find("axis");
  return axis == factors.end() || axis->second == name;
}

std::vector<SweepAxis> FindAxes(const Doc& doc, const std::vector<eval::Record>* records) {
  // First frame of each (axis) and (axis, value) in the records = the suite's order.
  std::map<std::string, double> axis_first;
  std::map<std::pair<std::string, std::string>, double> value_first;
  if (records) {
    for (const eval::Record& r : *records) {
      for (const auto& [name, value] : r.factors) {
        if (name == "axis" || !CellOnAxis(r.factors, name)) continue;
        const double frame = r.frame;
        auto [a, new_axis] = axis_first.emplace(name, frame);
        if (!new_axis) a->second = std::min(a->second, frame);
        auto [v, new_value] = value_first.emplace(std::make_pair(name, value), frame);
        if (!new_value) v->second = std::min(v->second, frame);
      }
    }
  }
  std::map<std::string, std::map<std::string, std::vector<const Cell*>>> by_axis;
  for (const Cell& cell : doc.cells)
    for (const auto& [name, value] : cell.factors)
      if (name != "axis" && CellOnAxis(cell.factors, name)) by_axis[name][value].push_back(&cell);
  constexpr double kNever = std::numeric_limits<double>::infinity();
  auto first = [](const auto& map, const auto& key) {
    auto it = map.find(key);
    return it == map.end() ? kNever : it->second;
  };
  std::vector<SweepAxis> axes;
  for (auto& [name, values] : by_axis) {
    SweepAxis axis{name, {}};
    for (auto& [value, cells] : values) axis.points.push_back({value, cells});
    std::stable_sort(axis.points.begin(), axis.points.end(),
                     [&, n = name](const AxisPoint& a, const AxisPoint& b) {
                       const double fa = first(value_first, std::make_pair(n, a.value));
                       const double fb = first(value_first, std::make_pair(n, b.value));
                       if (fa != fb) return fa < fb;
                       return SortKey(a.value) < SortKey(b.value);
                     });
    axes.push_back(std::move(axis));
  }
  std::stable_sort(axes.begin(), axes.end(), [&](const SweepAxis& a, const SweepAxis& b) {
    return first(axis_first, a.name) < first(axis_first, b.name);
  });
  return axes;
}

// Mean over the point's cells of one value of a row (the overall row when
// `class_name` is empty); NaN when no cell has that class.
template <typename Getter>
double CellMean(const AxisPoint& point, const std::string& class_name, Getter get) {
  double sum = 0;
  int n = 0;
  for (const Cell* cell : point.cells) {
    const Row* row = class_name.empty() ? &cell->overall : nullptr;
    for (const Row& r : cell->per_class)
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
std::string ApCell(double v) {
  const double a = std::isfinite(v) ? std::clamp(v / 100.0, 0.0, 1.0) * 0.32 : 0.0;
  return fmt::format("<td class=\"num\" style=\"background:rgba(37,99,235,{:.3f})\">{}</td>", a,
                     Pct(v));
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
tr.mean td { font-weight: 650; border-bottom: 1px solid #d1d5db; }
.swatch { display: inline-block; width: 10px; height: 10px; border-radius: 2px;
  margin-right: 6px; vertical-align: -1px; }
.plot { overflow-x: auto; }
.plot svg { display: block; max-width: 100%; height: auto; }
.axis-block { border-top: 1px solid #eef0f3; padding-top: 6px; margin-top: 12px; }
.axis-block:first-of-type { border-top: none; margin-top: 0; }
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
    shown = FormatValue(value, value < 10 ? 3 : 1) + " s";
  }
  std::replace(label.begin(), label.end(), '_', ' ');
  return Fact(label, Esc(shown));
}

std::string HeaderHtml(const Doc& doc, const std::vector<eval::Record>* records) {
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

std::string ClassCell(const Row& row) {
  if (row.name == "mean") return "<td class=\"left\">mean over classes</td>";
  return fmt::format(
      "<td class=\"left\"><span class=\"swatch\" style=\"background:{}\"></span>"
      "{}</td>",
      ClassColor(row.name), Esc(row.name));
}

std::string AccuracyTable(const Doc& doc) {
  std::string o =
      "<table class=\"metrics\">\n<thead>\n<tr class=\"group\"><th></th><th colspan=\"2\">"
      "</th><th colspan=\"3\">3D IoU AP, legacy NOCS IoU</th><th colspan=\"3\">3D IoU AP, "
      "exact IoU</th><th colspan=\"5\">pose AP (matched at IoU 0.1)</th></tr>\n"
      "<tr><th class=\"left\">class</th><th>objects</th><th>failures</th>";
  for (const auto& [key, label] : kPercent) o += "<th>" + Esc(label) + "</th>";
  o += "</tr>\n</thead>\n<tbody>\n";
  std::vector<const Row*> rows = {&doc.overall};
  for (const Row& r : doc.per_class) rows.push_back(&r);
  for (const Row* r : rows) {
    o += fmt::format("<tr{}>", r->name == "mean" ? " class=\"mean\"" : "");
    o += ClassCell(*r);
    o += fmt::format("<td class=\"num\">{}</td><td class=\"num\">{} ({}%)</td>", Count(r->objects),
                     Count(r->failures), Pct(100 * r->failure_rate));
    for (const auto& [key, label] : kPercent) o += ApCell(r->percent.at(key));
    o += "</tr>\n";
  }
  o += "</tbody>\n</table>\n";
  return o;
}

std::string ErrorTable(const Doc& doc) {
  std::string o =
      "<table class=\"errors\">\n<thead>\n<tr class=\"group\"><th></th><th></th>"
      "<th colspan=\"3\">rotation error (°)</th><th colspan=\"3\">translation error (cm)</th>"
      "<th colspan=\"3\">relative size error (%)</th></tr>\n"
      "<tr><th class=\"left\">class</th><th>predictions</th>";
  for (int i = 0; i < 3; ++i) o += "<th>mean</th><th>median</th><th>p90</th>";
  o += "</tr>\n</thead>\n<tbody>\n";
  std::vector<const Row*> rows = {&doc.overall};
  for (const Row& r : doc.per_class) rows.push_back(&r);
  for (const Row* r : rows) {
    o += fmt::format("<tr{}>", r->name == "mean" ? " class=\"mean\"" : "");
    o += r->name == "mean" ? "<td class=\"left\">all classes</td>" : ClassCell(*r);
    o += fmt::format("<td class=\"num\">{}</td>", Count(r->predictions));
    const std::tuple<Stats, double, int> groups[] = {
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

std::string MetricsSection(const Doc& doc) {
  std::string o = "<section class=\"card\">\n<h2>Accuracy</h2>\n";
  o += AccuracyTable(doc);
  o += "<p class=\"note\">Average precision in percent, NOCS-style (VOC all-point AP over "
       "predictions ranked by score; the mean is over the classes present). Legacy IoU is the "
       "official NOCS <code>compute_3d_iou_new</code> number, kept for comparison with published "
       "tables; exact IoU is the oriented-box IoU. Pose APs count only pairs matched at legacy "
       "IoU 0.1, so failures lower the IoU APs but not the pose APs (as in the official "
       "evaluation). See <code>src/eval/README.md</code>.</p>\n";
  o += "<h3>Errors</h3>\n" + ErrorTable(doc);
  o += "<p class=\"note\">Over the objects with a prediction; rotation error about the "
       "symmetry axis only for y-symmetric objects (bottle, bowl, can, mug with hidden "
       "handle).</p>\n</section>\n";
  return o;
}

std::vector<std::string> ClassesOnAxis(const SweepAxis& axis) {
  std::set<std::string> names;
  for (const AxisPoint& p : axis.points)
    for (const Cell* c : p.cells)
      for (const Row& r : c->per_class) names.insert(r.name);
  std::vector<std::string> out(names.begin(), names.end());
  std::stable_sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
    return ClassOrder(a) < ClassOrder(b);
  });
  return out;
}

std::string AxisHtml(const SweepAxis& axis, const HtmlReportOptions& options) {
  const AxisInfo info = DescribeAxis(axis.name);
  const std::string title = info.title ? info.title : axis.name;
  const std::string x_label = info.x_label ? info.x_label : axis.name;
  std::vector<double> xs;
  bool numeric = true;
  for (const AxisPoint& p : axis.points) {
    double v;
    numeric = numeric && ParseNumber(p.value, &v);
    xs.push_back(v);
  }
  PlotAxis x_axis;
  x_axis.label = x_label;
  if (!numeric) {
    for (size_t i = 0; i < axis.points.size(); ++i) {
      xs[i] = static_cast<double>(i);
      x_axis.categories.push_back(PrettyLabel(axis.points[i].value));
    }
  } else if (axis.points.size() == 1) {
    x_axis.min = xs[0] - 1, x_axis.max = xs[0] + 1;
  }
  const std::vector<std::string> classes = ClassesOnAxis(axis);
  std::vector<PlotPanel> panels;
  for (const std::string& metric : options.sweep_metrics) {
    PlotPanel panel;
    panel.title = PercentTitle(metric);
    panel.x = x_axis;
    panel.y.label = "AP (%)";
    panel.y.min = 0, panel.y.max = 100;
    auto get = [&metric](const Row& r) { return r.percent.at(metric); };
    for (const std::string& c : classes) {
      PlotSeries s;
      s.name = c;
      s.color = ClassColor(c);
      s.width = 1.4;
      s.opacity = 0.6;
      s.x = xs;
      for (const AxisPoint& p : axis.points) s.y.push_back(CellMean(p, c, get));
      panel.series.push_back(std::move(s));
    }
    PlotSeries mean;
    mean.name = "mean over classes";
    mean.color = kMeanColor;
    mean.width = 2.8;
    mean.x = xs;
    for (const AxisPoint& p : axis.points) mean.y.push_back(CellMean(p, "", get));
    panel.series.push_back(std::move(mean));
    panels.push_back(std::move(panel));
  }
  PlotLayout layout;
  layout.panel_width = options.sweep_metrics.size() >= 3 ? 400 : 480;
  size_t max_cells = 0;
  for (const AxisPoint& p : axis.points) max_cells = std::max(max_cells, p.cells.size());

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
  // The numbers behind the mean line.
  o += "<table class=\"axis\">\n<thead>\n<tr><th class=\"left\">" + Esc(axis.name) +
       "</th><th>objects</th><th>failures</th>";
  for (const std::string& metric : options.sweep_metrics)
    o += "<th>" + Esc(metric.rfind("IoU", 0) == 0 ? metric : PercentTitle(metric)) + "</th>";
  o += "<th>rot. median (°)</th><th>trans. median (cm)</th></tr>\n</thead>\n<tbody>\n";
  for (const AxisPoint& p : axis.points) {
    double objects = 0, failures = 0;
    for (const Cell* c : p.cells) objects += c->overall.objects, failures += c->overall.failures;
    o += fmt::format(
        "<tr><td class=\"left\">{}</td><td class=\"num\">{}</td>"
        "<td class=\"num\">{} ({}%)</td>",
        Esc(PrettyLabel(p.value)), Count(objects), Count(failures),
        Pct(objects > 0 ? 100 * failures / objects : 0.0));
    for (const std::string& metric : options.sweep_metrics)
      o += ApCell(CellMean(p, "", [&metric](const Row& r) { return r.percent.at(metric); }));
    o += fmt::format("<td class=\"num\">{}</td><td class=\"num\">{}</td></tr>\n",
                     Num(CellMean(p, "", [](const Row& r) { return r.rotation.median; }), 2),
                     Num(CellMean(p, "", [](const Row& r) { return r.translation.median; }), 2));
  }
  o += "</tbody>\n</table>\n</div>\n";
  return o;
}

std::string SweepSection(const Doc& doc, const std::vector<eval::Record>* records,
                         const HtmlReportOptions& options) {
  std::string o = "<section class=\"card\" id=\"sweeps\">\n<h2>Robustness sweeps</h2>\n";
  const std::vector<SweepAxis> axes = FindAxes(doc, records);
  if (axes.empty()) {
    o += "<p class=\"note\">This run has no sweep axes (metrics.json has no per-cell "
         "entries).</p>\n</section>\n";
    return o;
  }
  o += fmt::format(
      "<p class=\"note\">Accuracy against each swept factor, one line per class "
      "and the class mean (bold). {} axes, {} cells.</p>\n",
      axes.size(), doc.cells.size());
  for (const SweepAxis& axis : axes) o += AxisHtml(axis, options);
  o += "</section>\n";
  return o;
}

// AP curves of the overall metrics against the threshold grids (the NOCS-paper figure).
std::string CurvesSection(const Doc& doc) {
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
    std::vector<double> Curves::*curve;
    double x_max, x_scale;
  };
  const Spec specs[] = {
      {"AP vs 3D IoU threshold (exact IoU)", "IoU threshold (%)", &doc.grid_iou, &Curves::iou_true,
       100, 100},
      {"AP vs rotation threshold", "rotation threshold (degrees)", &doc.grid_degree,
       &Curves::degree, 60, 1},
      {"AP vs translation threshold", "translation threshold (cm)", &doc.grid_shift, &Curves::shift,
       10, 1},
  };
  std::vector<PlotPanel> panels;
  for (const Spec& spec : specs) {
    PlotPanel panel;
    panel.title = spec.title;
    panel.x.label = spec.x_label;
    panel.x.min = 0, panel.x.max = spec.x_max;
    panel.y.label = "AP (%)";
    panel.y.min = 0, panel.y.max = 100;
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
    panels[0].x.min = 0, panels[0].x.max = rot_max;
    panels[0].x_refs = {5, 10};
    panels[1].title = "Translation error CDF";
    panels[1].x.label = "translation error (cm)";
    panels[1].x.min = 0, panels[1].x.max = trans_max;
    panels[1].x_refs = {2, 5, 10};
    for (PlotPanel& p : panels) {
      p.y.label = "objects with error ≤ x (%)";
      p.y.min = 0, p.y.max = 100;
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
  if (!(rotation_cdf_max_deg >= 0) || !(translation_cdf_max_cm >= 0))
    ThrowInputError("report: CDF ranges must be >= 0 (got {}, {})", rotation_cdf_max_deg,
                    translation_cdf_max_cm);
}

std::string BuildHtmlReport(const json& metrics, const std::string& source,
                            const std::vector<eval::Record>* records,
                            const HtmlReportOptions& options) {
  options.Check();
  const Doc doc = ParseDoc(metrics, source);
  if (records && records->empty()) records = nullptr;
  std::string o =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  o += fmt::format("<title>rbpsim report: {} ({})</title>\n", Esc(doc.suite), Esc(doc.estimator));
  o += fmt::format("<style>{}</style>\n</head>\n<body>\n<main>\n", kCss);
  o += HeaderHtml(doc, records);
  o += MetricsSection(doc);
  o += SweepSection(doc, records, options);
  o += CurvesSection(doc);
  if (records) o += DistributionSection(*records, options);
  o += fmt::format(
      "<footer>Written by <code>rbpsim report</code> from metrics.json (schema "
      "rbpsim.metrics v{}){}.</footer>\n",
      kMetricsSchemaVersion,
      records ? fmt::format(" and records.jsonl ({} records)", records->size()) : std::string());
  o += "</main>\n</body>\n</html>\n";
  return o;
}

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
  const std::string html =
      BuildHtmlReport(metrics, metrics_path.string(), have_records ? &records : nullptr, options);
  WriteFileAtomic(out, html);
}

}  // namespace rbpsim::report
