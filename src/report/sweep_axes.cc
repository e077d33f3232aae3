#include "report/sweep_axes.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <utility>

namespace rbpsim::report {
namespace {

// A cell belongs to axis `name` when it has the factor and, in `each` sweeps
// (factor "axis"), when it is that axis's cell.
bool CellOnAxis(const std::map<std::string, std::string>& factors, const std::string& name) {
  auto it = factors.find(name);
  if (it == factors.end()) return false;
  auto axis = factors.find("axis");
  return axis == factors.end() || axis->second == name;
}

// Fallback order without records: numbers and "lo:hi" ranges by value, words first.
double SortKey(const std::string& label) {
  double v;
  if (ParseFactorNumber(label, &v)) return v;
  const size_t colon = label.find(':');
  double lo, hi;
  if (colon != std::string::npos && ParseFactorNumber(label.substr(0, colon), &lo) &&
      ParseFactorNumber(label.substr(colon + 1), &hi))
    return 0.5 * (lo + hi);
  return -std::numeric_limits<double>::infinity();
}

}  // namespace

bool ParseFactorNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(*value);
}

std::string PrettyFactorLabel(const std::string& label) {
  const size_t colon = label.find(':');
  double lo, hi;
  if (colon != std::string::npos && ParseFactorNumber(label.substr(0, colon), &lo) &&
      ParseFactorNumber(label.substr(colon + 1), &hi))
    return label.substr(0, colon) + "–" + label.substr(colon + 1);
  return label;
}

std::vector<SweepAxis> FindSweepAxes(const MetricsDoc& doc,
                                     const std::vector<eval::Record>* records) {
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
  std::map<std::string, std::map<std::string, std::vector<const MetricsCell*>>> by_axis;
  for (const MetricsCell& cell : doc.cells)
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
                     [&, n = name](const SweepPoint& a, const SweepPoint& b) {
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

}  // namespace rbpsim::report
