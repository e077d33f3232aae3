#pragma once
// 95 % intervals for the figures of one run (report tables and plots):
// a percentile bootstrap over images of the reported APs. Images, not objects,
// are the unit (the objects of a frame share its camera, occluder and noise;
// regression.h). A figure that is the mean over several sweep cells (a point
// of a sweep plot) is bootstrapped stratified: each draw resamples every
// cell's images within the cell, recomputes each cell's APs and averages them
// as the report does. The failure rate's interval is Wilson's (paired_tests.h).

#include <array>
#include <cstdint>
#include <vector>

#include "eval/paired_tests.h"
#include "eval/record.h"
#include "eval/summary.h"

namespace rbpsim::eval {

struct BootstrapOptions {
  int draws = 1000;          ///< bootstrap resamples
  double confidence = 0.95;  ///< two-sided
  uint64_t seed = 7;         ///< draw b of group g: Rng::Derive(seed, {g, b})
  /// Throws InputError when draws < 100 or confidence is not in (0, 1).
  void Check() const;
};

/// Percentile intervals of the reported APs (percent, kReportedNames order) of
/// the mean over `groups` of each group's APs, drawing each group's images with
/// replacement. Empty groups are left out; no group gives [NaN, NaN].
/// Deterministic for given options.
std::array<Interval, kNumReported> BootstrapApIntervals(
    const std::vector<std::vector<Record>>& groups, const BootstrapOptions& options = {});

/// numpy-style linear-interpolation quantile of sorted, non-empty values.
double SortedQuantile(const std::vector<double>& sorted, double q);

}  // namespace rbpsim::eval
