#include "coverage/trend.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "core/error.h"
#include "core/rng.h"
#include "eval/paired_tests.h"

namespace rbpsim::coverage {
namespace {

// Penalised log-likelihood of (alpha, beta) on the standardised covariate z.
double Objective(const std::vector<double>& z, const std::vector<int>& y, double alpha, double beta,
                 double ridge) {
  double ll = 0.0;
  for (size_t i = 0; i < z.size(); ++i) {
    const double eta = alpha + beta * z[i];
    // log(1 + e^eta) computed without overflow.
    const double log1pexp = eta > 0 ? eta + std::log1p(std::exp(-eta)) : std::log1p(std::exp(eta));
    ll += y[i] * eta - log1pexp;
  }
  return ll - 0.5 * ridge * (alpha * alpha + beta * beta);
}

double Sigmoid(double eta) {
  return eta >= 0 ? 1.0 / (1.0 + std::exp(-eta)) : std::exp(eta) / (1.0 + std::exp(eta));
}

}  // namespace

double LogisticFit::operator()(double x) const { return Sigmoid(intercept + slope * x); }

LogisticFit FitLogistic(const std::vector<double>& x, const std::vector<int>& y, double ridge) {
  if (x.size() != y.size() || x.empty())
    ThrowInputError("logistic fit: need as many outcomes as covariates (>= 1)");
  const double n = static_cast<double>(x.size());
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / n;
  double var = 0.0;
  for (const double v : x) var += (v - mean) * (v - mean) / n;
  // A (numerically) constant covariate: z = 0, the fit is the pass rate.
  const bool constant = std::sqrt(var) <= 1e-12 * (std::fabs(mean) + 1);
  const double sd = constant ? 1.0 : std::sqrt(var);
  std::vector<double> z(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    if (y[i] != 0 && y[i] != 1)
      ThrowInputError("logistic fit: outcomes must be 0 or 1 (got {})", y[i]);
    z[i] = constant ? 0.0 : (x[i] - mean) / sd;
  }
  // Newton on the strictly concave penalised likelihood, halving steps that do
  // not increase it (far from the optimum a full step can overshoot).
  double alpha = 0.0, beta = 0.0;
  double f = Objective(z, y, alpha, beta, ridge);
  LogisticFit fit;
  for (int it = 1; it <= 200; ++it) {
    double g0 = -ridge * alpha, g1 = -ridge * beta, h00 = ridge, h01 = 0.0, h11 = ridge;
    for (size_t i = 0; i < z.size(); ++i) {
      const double p = Sigmoid(alpha + beta * z[i]), w = p * (1 - p);
      g0 += y[i] - p;
      g1 += (y[i] - p) * z[i];
      h00 += w;
      h01 += w * z[i];
      h11 += w * z[i] * z[i];
    }
    const double det = h00 * h11 - h01 * h01;
    const double d0 = (h11 * g0 - h01 * g1) / det, d1 = (h00 * g1 - h01 * g0) / det;
    double step = 1.0, f_new = f;
    for (int half = 0; half < 40; ++half, step *= 0.5) {
      f_new = Objective(z, y, alpha + step * d0, beta + step * d1, ridge);
      if (f_new >= f) break;
    }
    alpha += step * d0;
    beta += step * d1;
    fit.iterations = it;
    const bool small = std::fabs(step * d0) + std::fabs(step * d1) < 1e-10;
    f = f_new;
    if (small) {
      fit.converged = true;
      break;
    }
  }
  fit.slope = beta / sd;
  fit.intercept = alpha - beta * mean / sd;
  return fit;
}

void TrendOptions::Check() const {
  if (bootstrap < 1) ThrowInputError("bootstrap resamples must be >= 1 (got {})", bootstrap);
  if (!(confidence > 0 && confidence < 1))
    ThrowInputError("confidence must be in (0, 1) (got {})", confidence);
  if (bins < 1) ThrowInputError("bins must be >= 1 (got {})", bins);
  if (grid < 2) ThrowInputError("grid must be >= 2 (got {})", grid);
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

Trend FitTrend(const std::vector<double>& x, const std::vector<int>& y,
               const std::vector<int64_t>& clusters, const TrendOptions& options) {
  options.Check();
  if (x.empty() || x.size() != y.size() || x.size() != clusters.size())
    ThrowInputError("trend: need one outcome and one cluster per covariate (got {}, {}, {})",
                    x.size(), y.size(), clusters.size());
  Trend t;
  t.n = static_cast<int>(x.size());
  t.passes = std::accumulate(y.begin(), y.end(), 0);
  t.fit = FitLogistic(x, y);
  const double x_min = *std::min_element(x.begin(), x.end());
  const double x_max = *std::max_element(x.begin(), x.end());
  for (int g = 0; g < options.grid; ++g) {
    const double v = x_min + (x_max - x_min) * g / (options.grid - 1);
    t.grid.push_back(v);
    t.rate.push_back(t.fit(v));
  }

  // Cluster bootstrap: members of each cluster, in first-appearance order.
  std::map<int64_t, int> cluster_index;
  std::vector<std::vector<int>> members;
  for (size_t i = 0; i < clusters.size(); ++i) {
    const auto [it, fresh] = cluster_index.emplace(clusters[i], static_cast<int>(members.size()));
    if (fresh) members.emplace_back();
    members[static_cast<size_t>(it->second)].push_back(static_cast<int>(i));
  }
  t.clusters = static_cast<int>(members.size());
  std::vector<std::vector<double>> curves(t.grid.size());
  std::vector<double> slopes;
  Rng rng = Rng::Derive(options.seed, {0x7e4d'0001});
  std::vector<double> bx;
  std::vector<int> by;
  for (int b = 0; b < options.bootstrap; ++b) {
    bx.clear();
    by.clear();
    for (size_t k = 0; k < members.size(); ++k) {
      const auto& m =
          members[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(members.size()) - 1))];
      for (const int i : m) {
        bx.push_back(x[static_cast<size_t>(i)]);
        by.push_back(y[static_cast<size_t>(i)]);
      }
    }
    const LogisticFit f = FitLogistic(bx, by);
    slopes.push_back(f.slope);
    for (size_t g = 0; g < t.grid.size(); ++g) curves[g].push_back(f(t.grid[g]));
  }
  const double tail = 0.5 * (1 - options.confidence);
  t.slope_lo = Quantile(slopes, tail);
  t.slope_hi = Quantile(slopes, 1 - tail);
  t.share_slope_negative = static_cast<double>(std::count_if(slopes.begin(), slopes.end(),
                                                             [](double s) { return s < 0; })) /
                           static_cast<double>(slopes.size());
  for (auto& c : curves) {
    t.band_lo.push_back(Quantile(c, tail));
    t.band_hi.push_back(Quantile(c, 1 - tail));
  }

  // Equal-count bins over x (ties stay in one bin's order of the sort).
  std::vector<int> order(x.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return x[a] < x[b]; });
  const int bins = std::min(options.bins, t.n);
  for (int k = 0; k < bins; ++k) {
    const size_t lo = order.size() * k / bins, hi = order.size() * (k + 1) / bins;
    RateBin bin;
    bin.x_lo = x[order[lo]];
    bin.x_hi = x[order[hi - 1]];
    for (size_t i = lo; i < hi; ++i) {
      bin.x_mean += x[order[i]] / static_cast<double>(hi - lo);
      bin.passes += y[order[i]];
    }
    bin.n = static_cast<int>(hi - lo);
    bin.rate = static_cast<double>(bin.passes) / bin.n;
    const eval::Interval w = eval::WilsonInterval(bin.passes, bin.n, options.confidence);
    bin.lo = w.low;
    bin.hi = w.high;
    t.bins.push_back(bin);
  }
  return t;
}

}  // namespace rbpsim::coverage
