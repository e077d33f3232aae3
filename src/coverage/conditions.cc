#include "coverage/conditions.h"

#include <algorithm>
#include <cmath>

namespace rbpsim::coverage {

const char* SupportName(Support s) {
  switch (s) {
    case Support::kBelow:
      return "below";
    case Support::kAbove:
      return "above";
    case Support::kGap:
      return "gap";
    default:
      return "inside";
  }
}

namespace {

// Is [lo, hi] covered by the union of `support`? Sweeps the sorted intervals.
bool Covered(std::vector<Interval> support, const Interval& a, double tol) {
  std::sort(support.begin(), support.end(),
            [](const Interval& x, const Interval& y) { return x.lo < y.lo; });
  double reach = a.lo;  // everything below `reach` is covered
  bool started = false;
  for (const Interval& s : support) {
    if (s.lo - tol > reach) break;
    if (s.hi + tol >= reach) {
      started = true;
      reach = std::max(reach, s.hi);
      if (reach + tol >= a.hi) return true;
    }
  }
  return started && reach + tol >= a.hi;
}

}  // namespace

Support Classify(const std::vector<Interval>& support, const std::vector<Interval>& ask,
                 double tolerance) {
  if (support.empty()) return ask.empty() ? Support::kInside : Support::kAbove;
  double lo = support.front().lo, hi = support.front().hi;
  for (const Interval& s : support) {
    lo = std::min(lo, s.lo);
    hi = std::max(hi, s.hi);
  }
  bool below = false, above = false, gap = false;
  for (const Interval& a : ask) {
    if (a.hi > hi + tolerance) above = true;
    if (a.lo < lo - tolerance) below = true;
    if (!Covered(support, {std::max(a.lo, lo), std::min(a.hi, hi)}, tolerance) &&
        std::max(a.lo, lo) <= std::min(a.hi, hi))
      gap = true;
  }
  if (above) return Support::kAbove;
  if (below) return Support::kBelow;
  return gap ? Support::kGap : Support::kInside;
}

void FactorCoverage::Add(const std::string& label, const std::vector<Interval>& ask) {
  for (FactorCell& c : cells) {
    const bool same =
        c.ask.size() == ask.size() && std::equal(c.ask.begin(), c.ask.end(), ask.begin(),
                                                 [](const Interval& x, const Interval& y) {
                                                   return x.lo == y.lo && x.hi == y.hi;
                                                 });
    if (same) {
      c.cells.push_back(label);
      return;
    }
  }
  cells.push_back({{label}, ask, Classify(train, ask)});
}

int FactorCoverage::Flagged() const {
  return static_cast<int>(std::count_if(cells.begin(), cells.end(), [](const FactorCell& c) {
    return c.status != Support::kInside;
  }));
}

}  // namespace rbpsim::coverage
