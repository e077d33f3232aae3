#pragma once
// Accuracy against a covariate (here: a test object's Chamfer distance to the
// training support): pass/fail outcomes y_i in {0, 1} at x_i, grouped in
// clusters (the frames: objects of one frame share camera, sensor noise and
// occluder, so they are not independent).
//
// The trend is a logistic regression P(pass | x) = 1 / (1 + exp(-(a + b x))),
// fitted by Newton's method (IRLS) with a weak ridge on the standardised
// coefficients so that a separable sample (all pass, or all pass below some x)
// gives a finite fit. Its interval is a cluster bootstrap: whole frames are
// resampled with replacement and the fit repeated; the band is the pointwise
// percentile interval of the fitted curve, the slope interval the percentile
// interval of b. Binned pass rates with Wilson intervals (eval/paired_tests.h)
// are reported beside it, as a check of the logistic form that assumes none.
// [Reference] Efron & Tibshirani, An Introduction to the Bootstrap, 1993, ch. 13
// (percentile intervals); Field & Welsh, JRSS-B 2007 (cluster bootstrap).

#include <cstdint>
#include <vector>

namespace rbpsim::coverage {

struct LogisticFit {
  double intercept = 0.0;  ///< a, in the units of x
  double slope = 0.0;      ///< b, per unit of x
  int iterations = 0;
  bool converged = false;
  double operator()(double x) const;  ///< P(pass | x)
};

/// Maximum penalised likelihood fit. `ridge` is the penalty on the coefficients
/// of the standardised covariate ((x - mean) / sd), in units of log-likelihood
/// per coefficient squared. Needs x.size() == y.size() >= 1 and y_i in {0, 1}.
LogisticFit FitLogistic(const std::vector<double>& x, const std::vector<int>& y,
                        double ridge = 1e-3);

struct TrendOptions {
  int bootstrap = 1000;      ///< cluster resamples
  double confidence = 0.95;  ///< of the band, the slope interval and the Wilson bins
  int bins = 5;              ///< equal-count bins of x for the Wilson rates
  int grid = 41;             ///< points of the fitted curve between min and max x
  uint64_t seed = 1;         ///< the resampling's Rng seed
  void Check() const;        ///< InputError on non-positive counts or confidence outside (0, 1)
};

struct RateBin {
  double x_lo = 0.0, x_hi = 0.0, x_mean = 0.0;
  int n = 0, passes = 0;
  double rate = 0.0, lo = 0.0, hi = 0.0;  ///< Wilson interval
};

struct Trend {
  int n = 0, passes = 0, clusters = 0;
  LogisticFit fit;
  double slope_lo = 0.0, slope_hi = 0.0;  ///< bootstrap percentile interval of b
  /// Share of resamples with b < 0 (accuracy falling with x); a one-sided
  /// bootstrap p-value for "no fall" is 1 minus it.
  double share_slope_negative = 0.0;
  std::vector<double> grid, rate, band_lo, band_hi;  ///< fitted curve and its pointwise band
  std::vector<RateBin> bins;
};

/// The fit, its cluster-bootstrap band and the Wilson bins. `clusters[i]` is
/// the cluster id of observation i (any integers). Deterministic for a seed.
/// Throws InputError for mismatched sizes or an empty sample.
Trend FitTrend(const std::vector<double>& x, const std::vector<int>& y,
               const std::vector<int64_t>& clusters, const TrendOptions& options = {});

/// q-quantile (numpy's linear interpolation) of `v` (copied, sorted); NaN when empty.
double Quantile(std::vector<double> v, double q);

}  // namespace rbpsim::coverage
