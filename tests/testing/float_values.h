#pragma once
// Inputs for tests that a vectorised or branch-free float rule gives the
// scalar rule's bits: a sweep of 32-bit patterns (NaNs, infinities,
// denormals, both signs) and the floats around a decision point.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace rbpsim::testing {

/// Every `stride`-th float bit pattern from 0 to 2^32 - 1, appended to `out`.
inline void AppendFloatBitPatterns(uint64_t stride, std::vector<float>* out) {
  for (uint64_t bits = 0; bits < (uint64_t{1} << 32); bits += stride) {
    float x;
    const auto b = static_cast<uint32_t>(bits);
    std::memcpy(&x, &b, sizeof x);
    out->push_back(x);
  }
}

/// `centre` rounded to float and its 3 float neighbours below and above.
inline void AppendFloatNeighbours(double centre, std::vector<float>* out) {
  float x = static_cast<float>(centre);
  for (int i = 0; i < 3; ++i) x = std::nextafter(x, -std::numeric_limits<float>::infinity());
  for (int i = 0; i < 7; ++i, x = std::nextafter(x, std::numeric_limits<float>::infinity()))
    out->push_back(x);
}

}  // namespace rbpsim::testing
