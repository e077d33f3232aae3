#pragma once
// Small exact statistics for the regression gate and the report tables:
// Wilson score intervals for pass rates, McNemar's exact test for paired
// pass/fail outcomes, and Holm's step-down correction for several metrics.
// [Reference] Wilson, JASA 1927; McNemar, Psychometrika 1947; Holm, Scand. J.
// Statist. 1979. Formulas in ../shared/design/statistics_and_coverage.md.

#include <cstdint>
#include <vector>

namespace rbpsim::eval {

struct Interval {
  double low = 0.0;
  double high = 0.0;
};

/// z with P(Z <= z) = p for a standard normal Z, p in (0, 1) (|error| < 1e-12).
double NormalQuantile(double p);

/// Wilson score interval of the pass rate successes / n (fractions in [0, 1])
/// at two-sided `confidence` (0.95: z = 1.96). n == 0 gives [0, 1].
Interval WilsonInterval(int64_t successes, int64_t n, double confidence = 0.95);

/// P(X <= k) for X ~ Binomial(n, 1/2).
double BinomialHalfCdf(int64_t k, int64_t n);

/// McNemar's exact test on paired pass/fail outcomes: `lost` objects pass in the
/// baseline and fail in the run, `gained` the reverse (only discordant pairs
/// count). Two-sided p = min(1, 2 P(X <= min(lost, gained))), X ~ Bin(lost + gained,
/// 1/2); 1 when there is no discordant pair.
double McNemarExactP(int64_t lost, int64_t gained);

/// Holm-Bonferroni adjusted p-values, in the input order: with p sorted
/// ascending, adjusted_(k) = max over j <= k of min(1, (m - j) p_(j)) (0-based k).
/// Rejecting where adjusted < alpha keeps the family-wise error rate at alpha.
std::vector<double> HolmAdjust(const std::vector<double>& p);

}  // namespace rbpsim::eval
