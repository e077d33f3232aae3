#include "report/metrics_doc.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/category.h"
#include "core/error.h"

namespace rbpsim::report {

const std::vector<std::string>& PercentKeys() {
  static const std::vector<std::string> keys = {
      "IoU25",   "IoU50",   "IoU75",    "IoU25_true", "IoU50_true", "IoU75_true",
      "5deg2cm", "5deg5cm", "10deg2cm", "10deg5cm",   "10deg10cm"};
  return keys;
}

int ClassOrder(const std::string& name) {
  for (Category c : kAllCategories)
    if (name == CategoryName(c)) return CategoryId(c);
  return kNumCategories;
}

namespace {

using json = nlohmann::json;

// Typed access to fields, with the field's path in every error.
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
  // A count: a whole number from 0 to 2^53 (the HTML report's intervals take
  // it as an integer; fuzz_eval_folder found failures > objects aborting there).
  double Count(const json& j, const std::string& key, const std::string& path) const {
    const double v = Number(j, key, path);
    if (!(v >= 0 && v <= 0x1p53 && std::floor(v) == v))
      Fail(Join(path, key), "must be a whole number >= 0");
    return v;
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

MetricsStats ParseStats(const Fields& f, const json& j, const std::string& path) {
  return {f.Number(j, "count", path), f.Number(j, "mean", path), f.Number(j, "median", path),
          f.Number(j, "p90", path)};
}

MetricsRow ParseRow(const Fields& f, const json& j, const std::string& name,
                    const std::string& path) {
  MetricsRow r;
  r.name = name;
  const std::string counts_path = Fields::Join(path, "counts");
  const json& counts = f.Object(j, "counts", path);
  r.objects = f.Count(counts, "objects", counts_path);
  r.predictions = f.Count(counts, "predictions", counts_path);
  r.failures = f.Count(counts, "failures", counts_path);
  if (r.predictions > r.objects || r.failures > r.objects)
    f.Fail(counts_path, "predictions and failures must not exceed objects");
  r.failure_rate = f.Number(counts, "failure_rate", counts_path);
  const std::string percent_path = Fields::Join(path, "percent");
  const json& percent = f.Object(j, "percent", path);
  for (const std::string& key : PercentKeys())
    r.percent[key] = f.Number(percent, key, percent_path);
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

std::vector<MetricsRow> ParseClasses(const Fields& f, const json& j, const std::string& path) {
  std::vector<MetricsRow> rows;
  for (const auto& [name, m] : j.items())
    rows.push_back(ParseRow(f, m, name, Fields::Join(path, name)));
  std::stable_sort(rows.begin(), rows.end(), [](const MetricsRow& a, const MetricsRow& b) {
    return ClassOrder(a.name) < ClassOrder(b.name);
  });
  return rows;
}

// ApCurves are optional as a whole; when present they must match the grids.
bool ParseCurves(const Fields& f, const json& m, const std::string& path, const MetricsDoc& doc,
                 ApCurves* out) {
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

}  // namespace

MetricsDoc ParseMetricsDoc(const json& j, const std::string& source) {
  const Fields f(source);
  if (!j.is_object()) f.Fail("(top level)", "must be an object");
  MetricsDoc doc;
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
    for (const MetricsRow& row : doc.per_class) {
      ApCurves c;
      if (ParseCurves(f, j["per_class"][row.name], "per_class." + row.name, doc, &c))
        doc.class_curves[row.name] = std::move(c);
    }
  }
  if (j.contains("per_cell")) {
    for (const auto& [key, cell_json] : f.Object(j, "per_cell", "").items()) {
      const std::string path = "per_cell." + key;
      MetricsCell cell;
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

}  // namespace rbpsim::report
