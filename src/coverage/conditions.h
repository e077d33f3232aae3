#pragma once
// Condition coverage: for each factor of a test suite (sensor level,
// visib_fract, mask error, camera distance and elevation, lid angle,
// deformation strength, family), the values the training suite produces
// (its support, a union of closed intervals) against what each test cell
// asks, with the cells outside the support flagged.

#include <string>
#include <vector>

namespace rbpsim::coverage {

struct Interval {
  double lo = 0.0, hi = 0.0;
};

/// Where a test cell's values lie relative to the training support.
enum class Support {
  kInside,  ///< every asked value is in the support
  kBelow,   ///< some asked value is below the smallest supported value
  kAbove,   ///< some asked value is above the largest supported value
  kGap,     ///< within [min, max] of the support but in a gap between its intervals
};
const char* SupportName(Support s);  ///< "inside", "below", "above", "gap"

/// Classifies `ask` (a union of intervals) against `support`; `tolerance`
/// absorbs rounding. Below and above at once reports kAbove (the harder side).
Support Classify(const std::vector<Interval>& support, const std::vector<Interval>& ask,
                 double tolerance = 1e-9);

struct FactorCell {
  std::vector<std::string> cells;  ///< labels of the test cells that ask for this
  std::vector<Interval> ask;
  Support status = Support::kInside;
};

struct FactorCoverage {
  std::string name;  ///< e.g. "noise_level", "visib_fract", "mask.jitter_px"
  std::string unit;  ///< e.g. "x", "px", "m", "deg"
  std::vector<Interval> train;
  std::vector<FactorCell> cells;  ///< one per distinct ask, in first-cell order
  std::string note;               ///< how support and ask were derived

  /// Adds `ask` for test cell `label` (merging equal asks) and classifies it.
  void Add(const std::string& label, const std::vector<Interval>& ask);
  int Flagged() const;  ///< cells not kInside
};

}  // namespace rbpsim::coverage
