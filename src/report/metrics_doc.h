#pragma once
// The parts of a metrics.json (schema in metrics_json.h) that the HTML report
// shows, read into plain structs. A missing or mistyped field throws InputError
// "source: path.to.field: what", e.g. "run/metrics.json: overall.percent.IoU50: missing".

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace rbpsim::report {

/// The "percent" keys every metrics entry has, in table order.
const std::vector<std::string>& PercentKeys();

/// Position of a class name in the official category order (bottle 0 ... mug 5),
/// 6 for a name that is not a category.
int ClassOrder(const std::string& name);

/// An "errors" entry: statistics over the objects with a prediction.
struct MetricsStats {
  double count = 0, mean = 0, median = 0, p90 = 0;
};

/// "overall" or one "per_class" entry of metrics.json (or of a sweep cell).
struct MetricsRow {
  std::string name;  ///< "mean" or a class name
  double objects = 0, predictions = 0, failures = 0, failure_rate = 0;
  std::map<std::string, double> percent;  ///< every PercentKeys() entry
  MetricsStats rotation, translation, size;
};

/// AP curves (fractions), one value per grid threshold.
struct ApCurves {
  std::vector<double> iou_legacy, iou_true, degree, shift;
};

/// One "per_cell" entry: the cell's factor values and its metrics.
struct MetricsCell {
  std::map<std::string, std::string> factors;
  MetricsRow overall;
  std::vector<MetricsRow> per_class;
};

/// The whole document; classes in official category order.
struct MetricsDoc {
  std::string suite, seed, estimator, commit, num_frames;
  std::vector<std::pair<std::string, double>> timing;
  MetricsRow overall;
  std::vector<MetricsRow> per_class;
  std::vector<double> grid_iou, grid_degree, grid_shift;
  bool has_curves = false;  ///< "overall" has "curves" (optional in the schema)
  ApCurves overall_curves;
  std::map<std::string, ApCurves> class_curves;  ///< classes whose entry has curves
  std::vector<MetricsCell> cells;
};

/// Reads `j` (a parsed metrics.json); `source` names it in errors. "run",
/// "overall" and "per_class" are required; "grids" + "curves" and "per_cell" are
/// optional, and curves must have one value per grid threshold.
MetricsDoc ParseMetricsDoc(const nlohmann::json& j, const std::string& source);

}  // namespace rbpsim::report
