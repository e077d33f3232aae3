#include "eval/bootstrap_ci.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/rng.h"

namespace rbpsim::eval {

void BootstrapOptions::Check() const {
  if (draws < 100) ThrowInputError("bootstrap draws must be >= 100 (got {})", draws);
  if (!(confidence > 0 && confidence < 1))
    ThrowInputError("bootstrap confidence must be in (0, 1) (got {})", confidence);
}

double SortedQuantile(const std::vector<double>& sorted, double q) {
  const double pos = q * (sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - lo) * (sorted[hi] - sorted[lo]);
}

std::array<Interval, kNumReported> BootstrapApIntervals(
    const std::vector<std::vector<Record>>& groups, const BootstrapOptions& options) {
  options.Check();
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::array<Interval, kNumReported> out;
  out.fill({kNaN, kNaN});
  std::vector<std::vector<ImageMatches>> images;
  for (const std::vector<Record>& g : groups)
    if (!g.empty()) images.push_back(MatchImages(g));
  if (images.empty()) return out;
  std::vector<ReportedApCalculator> calculators;
  calculators.reserve(images.size());
  for (const auto& im : images) calculators.emplace_back(im);

  std::array<std::vector<double>, kNumReported> draws;
  std::vector<int> selection;
  for (int b = 0; b < options.draws; ++b) {
    std::array<double, kNumReported> sum{};
    for (size_t g = 0; g < images.size(); ++g) {
      const int n = static_cast<int>(images[g].size());
      Rng rng = Rng::Derive(options.seed, {static_cast<uint64_t>(g), static_cast<uint64_t>(b)});
      selection.resize(n);
      for (int& i : selection) i = static_cast<int>(rng.UniformInt(0, n - 1));
      const auto aps = calculators[g](selection);
      for (int k = 0; k < kNumReported; ++k) sum[k] += aps[k];
    }
    for (int k = 0; k < kNumReported; ++k) draws[k].push_back(sum[k] / images.size());
  }
  const double tail = 0.5 * (1.0 - options.confidence);
  for (int k = 0; k < kNumReported; ++k) {
    std::vector<double>& d = draws[k];
    d.erase(std::remove_if(d.begin(), d.end(), [](double x) { return !std::isfinite(x); }),
            d.end());
    if (d.empty()) continue;
    std::sort(d.begin(), d.end());
    out[k] = {SortedQuantile(d, tail), SortedQuantile(d, 1.0 - tail)};
  }
  return out;
}

}  // namespace rbpsim::eval
