// AVX2 kernels of the amodal pass (avx2_kernels.h): which pixels of an
// object's box must be traced, 8 pixels of a row at a time, and the dense
// packing and tracing of those rays in 8-wide packets (AmodalCull::Want16
// and TraceAmodal16 of avx512_amodal.cc on AVX2; read their comments for
// the reasons). Compiled with -mavx2 (this file only, no -mfma) and called
// only on CPUs with AVX2; everything but the declared kernels is in an
// anonymous namespace, so no inline code is shared with the baseline files.

#include <immintrin.h>

#include <algorithm>
#include <limits>
#include <memory>

#include "renderer/avx2_kernels.h"
#include "renderer/avx2_simd.h"
#include "renderer/kernel_shared.h"
#include "renderer/portable_shading.h"

#ifndef __AVX2__
#error "avx2_amodal.cc must be compiled with -mavx2"
#endif
#ifdef __FMA__
#error "avx2_amodal.cc must be compiled without -mfma (unfused products and sums)"
#endif

namespace rbpsim::renderer {
namespace {

// AmodalCull::Want16 on the 8 pixels (u + i, v), lanes i in `in_tile`: the
// lanes to trace, their tnear in tnear_out[8]. The same decisions and float
// operations as Want16 and the amodal pass's scalar want().
unsigned AmodalWant8(const AmodalCull& cull, int u, int v, unsigned in_tile, float* tnear_out) {
  const __m256i lane_u =
      _mm256_add_epi32(_mm256_set1_epi32(u), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  const int lo = cull.span_lo[v - cull.by0], hi = cull.span_hi[v - cull.by0];
  // lane_u >= lo and lane_u <= hi
  const unsigned hull = in_tile & ~Bits8(_mm256_cmpgt_epi32(_mm256_set1_epi32(lo), lane_u)) &
                        ~Bits8(_mm256_cmpgt_epi32(lane_u, _mm256_set1_epi32(hi))) & 0xFFu;
  if (!hull) return 0;
  unsigned image = 0;
  __m256 d = _mm256_setzero_ps();
  __m256i inst = _mm256_setzero_si256();
  if (v >= 0 && v < cull.h) {
    const int first_in = std::max(0, -u), last_in = std::min(8, cull.w - u);  // lanes in the image
    const unsigned in_image =
        first_in < last_in ? ((1u << last_in) - 1) & ~((1u << first_in) - 1) : 0u;
    image = hull & in_image;
    const ptrdiff_t p = static_cast<ptrdiff_t>(v) * cull.w + u;
    if (u >= 0 && u + 8 <= cull.w) {  // plain loads; lanes outside the hull are masked off below
      d = _mm256_loadu_ps(cull.depth + p);
      inst = _mm256_cvtepu16_epi32(
          _mm_loadu_si128(reinterpret_cast<const __m128i*>(cull.inst_map + p)));
    } else if (image) {
      alignas(32) float da[8] = {};
      alignas(32) int ia[8] = {};
      for (unsigned b = image; b; b &= b - 1) {
        const int i = __builtin_ctz(b);
        da[i] = cull.depth[p + i];
        ia[i] = cull.inst_map[p + i];
      }
      d = _mm256_load_ps(da);
      inst = _mm256_load_si256(reinterpret_cast<const __m256i*>(ia));
    }
  }
  const __m256 tnear = _mm256_mul_ps(d, _mm256_set1_ps(1.0f - 1e-5f));
  const __m256i id = _mm256_set1_epi32(cull.id);
  unsigned seen = Bits8(_mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_GT_OQ)) &
                  ~Bits8(_mm256_cmpeq_epi32(inst, id)) &
                  Bits8(_mm256_cmp_ps(tnear, _mm256_set1_ps(cull.z_beyond), _CMP_NGT_UQ));
  // The 8 columns' directions (lanes past the ray table's end are outside
  // the tile, so masked off).
  const RayGen& gen = *cull.gen;
  const int first = u - gen.x0;
  const int left = static_cast<int>(gen.dx.size()) - first;
  const __m256 dx = left >= 8
                        ? _mm256_loadu_ps(gen.dx.data() + first)
                        : _mm256_maskload_ps(gen.dx.data() + first, LaneMask8((1u << left) - 1));
  const __m256 dy = _mm256_set1_ps(gen.Dy(v));
  const unsigned on_support = seen & Bits8(_mm256_cmpeq_epi32(inst, _mm256_setzero_si256()));
  if (on_support) {
    for (int q = 0; q < cull.num_planes; ++q) {
      const float* pl = cull.plane[q];
      const __m256 nd = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(pl[0]), dx),
                                                    _mm256_mul_ps(_mm256_set1_ps(pl[1]), dy)),
                                      _mm256_set1_ps(pl[2]));
      const __m256 dist = _mm256_sub_ps(_mm256_mul_ps(nd, d), _mm256_set1_ps(pl[3]));
      const __m256 tol =
          _mm256_add_ps(_mm256_mul_ps(d, _mm256_set1_ps(AmodalCull::kOnPlaneRelative)),
                        _mm256_set1_ps(AmodalCull::kOnPlaneAbsolute));
      seen &= ~(on_support & Bits8(_mm256_cmp_ps(AbsPs(dist), tol, _CMP_LE_OQ)));
    }
  }
  unsigned box = hull;
  if (cull.bounded && (hull & (seen | ~image))) {
    // The ray against the widened mesh bbox (Want16): known misses only.
    __m256 t_in = _mm256_setzero_ps();
    __m256 t_out = _mm256_set1_ps(std::numeric_limits<float>::infinity());
    const __m256 tiny = _mm256_set1_ps(1e-30f);
    for (int k = 0; k < 3; ++k) {
      const __m256 dk =
          _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(cull.m[k][0]), dx),
                                      _mm256_mul_ps(_mm256_set1_ps(cull.m[k][1]), dy)),
                        _mm256_set1_ps(cull.m[k][2]));
      const __m256 dsafe = _mm256_blendv_ps(dk, tiny, _mm256_cmp_ps(AbsPs(dk), tiny, _CMP_LT_OQ));
      const __m256 inv = _mm256_div_ps(_mm256_set1_ps(1.0f), dsafe);
      const __m256 t0 = _mm256_mul_ps(_mm256_set1_ps(cull.lo[k] - cull.o[k]), inv);
      const __m256 t1 = _mm256_mul_ps(_mm256_set1_ps(cull.hi[k] - cull.o[k]), inv);
      t_in = _mm256_max_ps(t_in, _mm256_min_ps(t0, t1));
      t_out = _mm256_min_ps(t_out, _mm256_max_ps(t0, t1));
    }
    const __m256 t_out_wide = _mm256_mul_ps(t_out, _mm256_set1_ps(1.0f + 1e-4f));
    box = Bits8(_mm256_cmp_ps(t_in, t_out_wide, _CMP_LE_OQ));
    seen &= Bits8(_mm256_cmp_ps(d, t_out_wide, _CMP_LE_OQ));
  }
  const unsigned traced_in = image & seen & box;
  const unsigned traced_out = hull & ~image & box & 0xFFu;
  _mm256_storeu_ps(tnear_out, _mm256_and_ps(tnear, _mm256_castsi256_ps(LaneMask8(traced_in))));
  return traced_in | traced_out;
}

}  // namespace

void TraceAmodal8(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                  const AmodalCull& cull, const InstanceInfo& info, const uint16_t* face_parts,
                  uint16_t* hits, int bx0, int by0, int bw, unsigned ray_mask) {
  TraceAmodalPacked<8, 16, RTCRayHit8>(
      scene, gen, grid, begin, end,
      [&cull](int u, int v, unsigned in_tile, float* tnear) {
        return AmodalWant8(cull, u, v, in_tile, tnear);
      },
      [](const int* valid, RTCScene s, RTCIntersectContext* c, RTCRayHit8* rh) {
        rtcIntersect8(valid, s, c, rh);
      },
      info, face_parts, hits, bx0, by0, bw, ray_mask);
}

// FillKnownHits16 on AVX2, 16 pixels per step.
void FillKnownHits8(const uint16_t* inst_row, const uint16_t* part_row, uint16_t* hit_row, int u0,
                    int u1, uint16_t id) {
  const __m256i id_v = _mm256_set1_epi16(static_cast<short>(id));
  const __m256i one = _mm256_set1_epi16(1);
  int u = u0;
  for (; u + 16 <= u1; u += 16) {
    const __m256i eq = _mm256_cmpeq_epi16(
        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(inst_row + u)), id_v);
    if (_mm256_testz_si256(eq, eq)) continue;
    const __m256i value =
        part_row ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(part_row + u)) : one;
    __m256i* dst = reinterpret_cast<__m256i*>(hit_row + u);
    _mm256_storeu_si256(dst, _mm256_blendv_epi8(_mm256_loadu_si256(dst), value, eq));
  }
  for (; u < u1; ++u) {
    if (inst_row[u] == id) hit_row[u] = part_row ? part_row[u] : 1;
  }
}

// CountHitRow16 on AVX2, 16 labels per step.
void CountHitRow8(const uint16_t* row, int n, uint8_t* mask_row, int num_parts, int64_t* part_count,
                  int* count, int* first, int* last) {
  *count = 0;
  *first = *last = -1;
  const __m256i zero = _mm256_setzero_si256();
  const __m128i ones = _mm_set1_epi8(1);
  // 16 lanes of 16-bit compare results as 16 bits.
  auto bits16 = [](__m256i m) {
    return static_cast<unsigned>(_mm_movemask_epi8(
        _mm_packs_epi16(_mm256_castsi256_si128(m), _mm256_extracti128_si256(m, 1))));
  };
  int i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row + i));
    const __m256i miss = _mm256_cmpeq_epi16(v, zero);
    const unsigned hit = ~bits16(miss) & 0xFFFFu;
    if (!hit) continue;
    *count += __builtin_popcount(hit);
    if (*first < 0) *first = i + __builtin_ctz(hit);
    *last = i + 31 - __builtin_clz(hit);
    if (mask_row) {  // the mask row starts as zeros
      const __m128i hit8 = _mm_andnot_si128(
          _mm_packs_epi16(_mm256_castsi256_si128(miss), _mm256_extracti128_si256(miss, 1)), ones);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(mask_row + i), hit8);
    }
    for (int p = 1; p <= num_parts; ++p) {
      part_count[p - 1] += __builtin_popcount(
          bits16(_mm256_cmpeq_epi16(v, _mm256_set1_epi16(static_cast<short>(p)))));
    }
  }
  for (; i < n; ++i) {
    if (!row[i]) continue;
    ++*count;
    if (*first < 0) *first = i;
    *last = i;
    if (mask_row) mask_row[i] = 1;
    if (row[i] <= num_parts) ++part_count[row[i] - 1];
  }
}

}  // namespace rbpsim::renderer
