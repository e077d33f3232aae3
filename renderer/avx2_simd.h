#pragma once
// Internal to the AVX2 kernel files (avx2_full_pass.cc, avx2_amodal.cc):
// lane-mask helpers for 8 float / int lanes. In an anonymous namespace (one
// copy per file, see kernel_shared.h); include from -mavx2 files only.

#include <immintrin.h>

#ifndef __AVX2__
#error "avx2_simd.h is for files compiled with -mavx2"
#endif

namespace rbpsim::renderer {
namespace {  // NOLINT(build/namespaces): one copy per kernel file

// The 8 lanes whose bit is set in `bits`, as an all-ones / zero vector.
inline __m256i LaneMask8(unsigned bits) {
  const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  return _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(static_cast<int>(bits)), bit), bit);
}

// The lanes of a vector mask as bits.
inline unsigned Bits8(__m256 mask) { return static_cast<unsigned>(_mm256_movemask_ps(mask)); }
inline unsigned Bits8(__m256i mask) { return Bits8(_mm256_castsi256_ps(mask)); }

inline __m256 AbsPs(__m256 v) { return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), v); }

}  // namespace
}  // namespace rbpsim::renderer
