#pragma once
// Sweep axes of a run: which metrics.json cells vary which factor. In `each`
// sweeps a cell carries the factor "axis" = the varied axis; in `grid` sweeps
// every cell carries every axis. Factor values are strings as the scene suite
// writes them ("0.5", "0.3:0.5" for a range, "none", "heldout").

#include <string>
#include <vector>

#include "eval/record.h"
#include "report/metrics_doc.h"

namespace rbpsim::report {

/// One value of a sweep axis and the cells that have it (one in `each` sweeps,
/// one per combination of the other axes in `grid` sweeps).
struct SweepPoint {
  std::string value;
  std::vector<const MetricsCell*> cells;
};

/// A swept factor and its values in the suite's order.
struct SweepAxis {
  std::string name;
  std::vector<SweepPoint> points;
};

/// The axes of `doc` (every factor of a cell except "axis"), values and axes in
/// the order the suite lists them: the order of their first frame in `records`
/// (frame k belongs to cell k / frames). Without records (null or empty), values
/// are ordered by number (a range "lo:hi" by its midpoint, words first) and axes
/// by name.
std::vector<SweepAxis> FindSweepAxes(const MetricsDoc& doc,
                                     const std::vector<eval::Record>* records);

/// Parses a whole string as a finite number.
bool ParseFactorNumber(const std::string& text, double* value);
/// "0.3:0.5" -> "0.3–0.5" (en dash); anything else as is.
std::string PrettyFactorLabel(const std::string& label);

}  // namespace rbpsim::report
