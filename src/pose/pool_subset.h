#pragma once
// Which points a 3D-GCN Pool_layer keeps (rbp_pose_reference.md §1.1). The
// official code takes torch.randperm(n)[:n/rate], unseeded; rbpsim offers the
// same choice drawn from a seeded Rng, and a deterministic strided one.

#include <cstdint>
#include <string>
#include <vector>

#include "core/rng.h"

namespace rbpsim::pose {

enum class PoolMode {
  kRandom,   ///< a uniformly random subset (Fisher-Yates on a seeded Rng), official behaviour
  kStrided,  ///< indices 0, rate, 2·rate, ... (arange(0, n, rate)[:n/rate])
};

/// "random" or "strided"; throws InputError otherwise.
PoolMode ParsePoolMode(const std::string& text);
std::string PoolModeName(PoolMode mode);

/// n / rate indices in [0, n). `rng` is used only by kRandom.
std::vector<int64_t> PoolSubset(int n, int rate, PoolMode mode, Rng& rng);

}  // namespace rbpsim::pose
