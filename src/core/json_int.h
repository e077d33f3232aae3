#pragma once
// Whole numbers read from JSON files that are outside input (BOP and NOCS
// folders, priors, shard manifests). nlohmann's get<int>() converts whatever
// number the file holds: of 1e33 that is undefined behaviour (a float outside
// int; fuzz_bop found it in camera.json's "width", issue 16), and of 2^32 it
// wraps to 0. Header-only: its users link nlohmann_json themselves.

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "core/error.h"

namespace rbpsim {

/// `v` as an int in [lo, hi]: an integer JSON number (not 640.0), else an
/// InputError "what: must be an integer from lo to hi, got v".
inline int JsonInt(const nlohmann::json& v, const std::string& what,
                   int lo = std::numeric_limits<int>::min(),
                   int hi = std::numeric_limits<int>::max()) {
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (hi >= 0 && u <= static_cast<uint64_t>(hi) && static_cast<int64_t>(u) >= lo)
      return static_cast<int>(u);
  } else if (v.is_number_integer()) {
    const int64_t i = v.get<int64_t>();
    if (i >= lo && i <= hi) return static_cast<int>(i);
  }
  ThrowInputError("{}: must be an integer from {} to {}, got {}", what, lo, hi, v.dump());
}

/// `v` as a uint64_t: a non-negative integer JSON number, else an InputError.
inline uint64_t JsonUint64(const nlohmann::json& v, const std::string& what) {
  if (v.is_number_unsigned()) return v.get<uint64_t>();
  ThrowInputError("{}: must be a non-negative integer, got {}", what, v.dump());
}

}  // namespace rbpsim
