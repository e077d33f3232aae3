#include "eval/paired_tests.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"

namespace rbpsim::eval {

double NormalQuantile(double p) {
  RBPSIM_CHECK(p > 0.0 && p < 1.0);
  // Bisection on the CDF 0.5 erfc(-z / sqrt 2): 200 halvings of [-40, 40] reach
  // the resolution of double, and it runs only a few times per report.
  double lo = -40.0, hi = 40.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

Interval WilsonInterval(int64_t successes, int64_t n, double confidence) {
  RBPSIM_CHECK(successes >= 0 && successes <= n);
  if (n == 0) return {0.0, 1.0};
  const double z = NormalQuantile(0.5 + 0.5 * confidence);
  const double p = static_cast<double>(successes) / n, z2 = z * z;
  const double denominator = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denominator;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denominator;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double BinomialHalfCdf(int64_t k, int64_t n) {
  RBPSIM_CHECK(n >= 0);
  if (k < 0) return 0.0;
  if (k >= n) return 1.0;
  // Sum of C(n, i) / 2^n in log space (n may be thousands).
  const double log_half_n = n * std::log(0.5);
  double sum = 0.0;
  for (int64_t i = 0; i <= k; ++i)
    sum += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) +
                    log_half_n);
  return std::min(1.0, sum);
}

double McNemarExactP(int64_t lost, int64_t gained) {
  RBPSIM_CHECK(lost >= 0 && gained >= 0);
  const int64_t n = lost + gained;
  if (n == 0) return 1.0;
  return std::min(1.0, 2.0 * BinomialHalfCdf(std::min(lost, gained), n));
}

std::vector<double> HolmAdjust(const std::vector<double>& p) {
  const size_t m = p.size();
  std::vector<size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  std::vector<double> adjusted(m);
  double running = 0.0;
  for (size_t k = 0; k < m; ++k) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - k) * p[order[k]]));
    adjusted[order[k]] = running;
  }
  return adjusted;
}

}  // namespace rbpsim::eval
