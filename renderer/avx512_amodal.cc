// AVX-512 kernels of the amodal pass (avx512_kernels.h): which pixels of an
// object's box must be traced (from the full frame), dense packing and
// tracing of those rays, and the per-box counts. Compiled with -mavx512*
// (this file only) and called only on CPUs with AVX-512, so it defines no
// inline function or template that the baseline files also use (they would
// share one copy, which could be this file's).

// GCC 12's AVX-512 intrinsics start from _mm512_undefined_ps() and warn about
// it when inlined (a known false positive in its headers). Clang has no
// -Wmaybe-uninitialized (and would warn about the unknown group).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#pragma GCC diagnostic pop

#include <algorithm>
#include <limits>
#include <vector>

#include "renderer/avx512_kernels.h"
#include "renderer/kernel_shared.h"
#include "renderer/portable_shading.h"

#ifndef __AVX512BW__
#error "avx512_amodal.cc must be compiled with -mavx512f -mavx512bw -mavx512dq -mavx512vl"
#endif

namespace rbpsim::renderer {

// AmodalCull::Want16 (avx512_kernels.h).
uint16_t AmodalCull::Want16(int u, int v, uint16_t in_tile, float* tnear_out) const {
  // Lane i is pixel (u + i, v): one row's span, and one load of depths and
  // one of ids (a 4 x 4 block took four of each, and its masked 16-bit loads
  // were slow here).
  const __m512i lane_u =
      _mm512_add_epi32(_mm512_set1_epi32(u),
                       _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
  const __mmask16 hull =
      _mm512_mask_cmpge_epi32_mask(in_tile, lane_u, _mm512_set1_epi32(span_lo[v - by0])) &
      _mm512_cmple_epi32_mask(lane_u, _mm512_set1_epi32(span_hi[v - by0]));
  if (!hull) {
    return 0;
  }
  __mmask16 image = 0;
  __m512 d = _mm512_setzero_ps();
  __m256i inst = _mm256_setzero_si256();
  if (v >= 0 && v < h) {
    image = hull & _mm512_cmpge_epi32_mask(lane_u, _mm512_setzero_si512()) &
            _mm512_cmplt_epi32_mask(lane_u, _mm512_set1_epi32(w));
    const ptrdiff_t p = static_cast<ptrdiff_t>(v) * w + u;
    if (u >= 0 && u + 16 <= w) {  // plain loads; lanes outside the hull are masked off below
      d = _mm512_loadu_ps(depth + p);
      inst = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(inst_map + p));
    } else if (image) {
      d = _mm512_maskz_loadu_ps(image, depth + p);
      inst = _mm256_maskz_loadu_epi16(image, inst_map + p);
    }
  }
  const __m512 tnear = _mm512_mul_ps(d, _mm512_set1_ps(1.0f - 1e-5f));
  __mmask16 seen = _mm512_cmp_ps_mask(d, _mm512_setzero_ps(), _CMP_GT_OQ) &
                   _mm256_cmpneq_epi16_mask(inst, _mm256_set1_epi16(static_cast<short>(id))) &
                   _mm512_cmp_ps_mask(tnear, _mm512_set1_ps(z_beyond), _CMP_NGT_UQ);
  // The 16 columns' directions (lanes past the ray table's end are outside
  // the tile, so masked off).
  const int first = u - gen->x0;
  const __mmask16 in_table = static_cast<int>(gen->dx.size()) - first >= 16
                                 ? __mmask16{0xFFFF}
                                 : static_cast<__mmask16>((1u << (gen->dx.size() - first)) - 1);
  const __m512 dx = _mm512_maskz_loadu_ps(in_table, gen->dx.data() + first);
  const __m512 dy = _mm512_set1_ps(gen->Dy(v));
  const __mmask16 on_support = seen & _mm256_cmpeq_epi16_mask(inst, _mm256_setzero_si256());
  if (on_support) {
    for (int q = 0; q < num_planes; ++q) {
      // Signed distance of the frame's point d * (dx, dy, 1) from plane q.
      const __m512 nd = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(plane[q][0]), dx),
                                                    _mm512_mul_ps(_mm512_set1_ps(plane[q][1]), dy)),
                                      _mm512_set1_ps(plane[q][2]));
      const __m512 dist = _mm512_sub_ps(_mm512_mul_ps(nd, d), _mm512_set1_ps(plane[q][3]));
      const __m512 tol = _mm512_add_ps(_mm512_mul_ps(d, _mm512_set1_ps(kOnPlaneRelative)),
                                       _mm512_set1_ps(kOnPlaneAbsolute));
      seen &= ~(on_support & _mm512_cmp_ps_mask(_mm512_abs_ps(dist), tol, _CMP_LE_OQ));
    }
  }
  __mmask16 box = hull;
  if (bounded && (hull & (seen | ~image))) {
    // Ray parameter t (= depth z) where the ray is inside the widened
    // bbox, [t_in, t_out]. The object lies in the bbox, so a ray that
    // misses the box misses it, and where the full frame saw geometry
    // beyond t_out the object is not on the ray either (the frame would
    // have hit it first): known misses. The margins (1e-3 of the bbox
    // diagonal, 1e-4 relative on t) dwarf the float rounding of this test
    // and of Embree's instance transform, so only provable misses go.
    __m512 t_in = _mm512_setzero_ps();
    __m512 t_out = _mm512_set1_ps(std::numeric_limits<float>::infinity());
    for (int k = 0; k < 3; ++k) {
      const __m512 dk = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(m[k][0]), dx),
                                                    _mm512_mul_ps(_mm512_set1_ps(m[k][1]), dy)),
                                      _mm512_set1_ps(m[k][2]));
      // 1 / d with d = 0 taken as a tiny signed value: no 0 * inf NaN below.
      const __m512 tiny = _mm512_set1_ps(1e-30f);
      const __m512 dsafe =
          _mm512_mask_blend_ps(_mm512_cmp_ps_mask(_mm512_abs_ps(dk), tiny, _CMP_LT_OQ), dk, tiny);
      const __m512 inv = _mm512_div_ps(_mm512_set1_ps(1.0f), dsafe);
      const __m512 t0 = _mm512_mul_ps(_mm512_set1_ps(lo[k] - o[k]), inv);
      const __m512 t1 = _mm512_mul_ps(_mm512_set1_ps(hi[k] - o[k]), inv);
      t_in = _mm512_max_ps(t_in, _mm512_min_ps(t0, t1));
      t_out = _mm512_min_ps(t_out, _mm512_max_ps(t0, t1));
    }
    const __m512 t_out_wide = _mm512_mul_ps(t_out, _mm512_set1_ps(1.0f + 1e-4f));
    box = _mm512_cmp_ps_mask(t_in, t_out_wide, _CMP_LE_OQ);
    seen &= _mm512_cmp_ps_mask(d, t_out_wide, _CMP_LE_OQ);
  }
  // `image` holds only hull lanes inside the image.
  const __mmask16 traced_in = image & seen & box;
  const __mmask16 traced_out = static_cast<__mmask16>(hull & ~image & box);
  _mm512_store_ps(tnear_out, _mm512_maskz_mov_ps(traced_in, tnear));
  return traced_in | traced_out;
}

// The amodal pass's tracing with 16-wide packets: the lanes that want()
// selects are packed into dense packets (TraceAmodalPacked,
// kernel_shared.h), so Embree traces a third as many packets.
void TraceAmodal16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                   const AmodalCull& want, const InstanceInfo& info, const uint16_t* face_parts,
                   uint16_t* hits, int bx0, int by0, int bw, unsigned ray_mask) {
  TraceAmodalPacked<16, 8, RTCRayHit16>(
      scene, gen, grid, begin, end,
      [&want](int u, int v, unsigned in_tile, float* tnear) -> unsigned {
        return want.Want16(u, v, static_cast<__mmask16>(in_tile), tnear);
      },
      [](const int* valid, RTCScene s, RTCIntersectContext* c, RTCRayHit16* rh) {
        rtcIntersect16(valid, s, c, rh);
      },
      info, face_parts, hits, bx0, by0, bw, ray_mask);
}

// The amodal pass's per-box bookkeeping, 32 pixels per step (integer work:
// the same results as the scalar loops).
// hit_row[u] = part_row[u] (or 1 without parts) where inst_row[u] == id, u in [u0, u1).
void FillKnownHits16(const uint16_t* inst_row, const uint16_t* part_row, uint16_t* hit_row, int u0,
                     int u1, uint16_t id) {
  const __m512i id_v = _mm512_set1_epi16(static_cast<short>(id));
  const __m512i one = _mm512_set1_epi16(1);
  int u = u0;
  // Whole steps with plain loads and a blended plain store (masked 16-bit
  // loads and stores are slow here; nothing else writes `hit_row` now).
  for (; u + 32 <= u1; u += 32) {
    const __mmask32 eq = _mm512_cmpeq_epi16_mask(_mm512_loadu_si512(inst_row + u), id_v);
    if (!eq) continue;
    const __m512i value = part_row ? _mm512_loadu_si512(part_row + u) : one;
    _mm512_storeu_si512(hit_row + u,
                        _mm512_mask_blend_epi16(eq, _mm512_loadu_si512(hit_row + u), value));
  }
  if (u < u1) {
    const __mmask32 range = (__mmask32{1} << (u1 - u)) - 1;
    const __mmask32 eq =
        _mm512_mask_cmpeq_epi16_mask(range, _mm512_maskz_loadu_epi16(range, inst_row + u), id_v);
    const __m512i value = part_row ? _mm512_maskz_loadu_epi16(eq, part_row + u) : one;
    _mm512_mask_storeu_epi16(hit_row + u, eq, value);
  }
}

// Over a row of n hit labels (0 = miss): the count, first and last hit
// (-1 when none), 1 in mask_row (null = none) at the hits, and per label
// p in [1, num_parts] ++part_count[p - 1].
void CountHitRow16(const uint16_t* row, int n, uint8_t* mask_row, int num_parts,
                   int64_t* part_count, int* count, int* first, int* last) {
  *count = 0;
  *first = *last = -1;
  const __m256i ones = _mm256_set1_epi8(1);
  for (int i = 0; i < n; i += 32) {
    const bool whole = n - i >= 32;  // plain loads and stores (masked ones are slow here)
    const __mmask32 range = whole ? ~__mmask32{0} : (__mmask32{1} << (n - i)) - 1;
    const __m512i v =
        whole ? _mm512_loadu_si512(row + i) : _mm512_maskz_loadu_epi16(range, row + i);
    const __mmask32 hit = _mm512_test_epi16_mask(v, v);
    if (!hit) continue;
    *count += __builtin_popcount(hit);
    if (*first < 0) *first = i + __builtin_ctz(hit);
    *last = i + 31 - __builtin_clz(hit);
    if (mask_row && whole) {  // the mask row starts as zeros
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(mask_row + i),
                          _mm256_maskz_mov_epi8(hit, ones));
    } else if (mask_row) {
      _mm256_mask_storeu_epi8(mask_row + i, hit, ones);
    }
    for (int p = 1; p <= num_parts; ++p) {
      const __m512i label = _mm512_set1_epi16(static_cast<short>(p));
      part_count[p - 1] += __builtin_popcount(_mm512_mask_cmpeq_epi16_mask(hit, v, label));
    }
  }
}

}  // namespace rbpsim::renderer
