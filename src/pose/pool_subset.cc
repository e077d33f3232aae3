#include "pose/pool_subset.h"

#include <numeric>

#include "core/error.h"

namespace rbpsim::pose {

PoolMode ParsePoolMode(const std::string& text) {
  if (text == "random") return PoolMode::kRandom;
  if (text == "strided") return PoolMode::kStrided;
  ThrowInputError("unknown pooling mode \"{}\" (expected strided or random)", text);
}

std::string PoolModeName(PoolMode mode) { return mode == PoolMode::kRandom ? "random" : "strided"; }

std::vector<int64_t> PoolSubset(int n, int rate, PoolMode mode, Rng& rng) {
  RBPSIM_CHECK_GT(rate, 0);
  const int keep = n / rate;
  std::vector<int64_t> idx;
  if (mode == PoolMode::kStrided) {
    for (int i = 0; i < keep; ++i) idx.push_back(static_cast<int64_t>(i) * rate);
    return idx;
  }
  idx.resize(n);
  std::iota(idx.begin(), idx.end(), 0);
  // Partial Fisher-Yates: the first `keep` entries are a uniform random subset in random order.
  for (int i = 0; i < keep; ++i) {
    const int64_t j = rng.UniformInt(i, n - 1);
    std::swap(idx[i], idx[j]);
  }
  idx.resize(keep);
  return idx;
}

}  // namespace rbpsim::pose
