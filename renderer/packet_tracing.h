#pragma once
// Internal to rbpsim_renderer: what every pass shares to cast primary rays
// in packets (packet shapes, the per-pixel ray table, tiles, where a packet's
// outputs go) and the portable packet tracer with its SSE helpers. This
// header keeps the baseline ISA (SSE2/3): the AVX-512 versions live in the
// avx512_*.cc files, which only the run-time dispatch calls.

#include <embree3/rtcore.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/camera.h"

namespace rbpsim::renderer {

// 16-wide (4x4 pixels), 8-wide (4x2) or 4-wide (4x1) packets.
template <int N>
struct Packet;
template <>
struct Packet<16> {
  using RayHit = RTCRayHit16;
  static constexpr int kW = 4, kH = 4;
  static void Intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* rh) {
    rtcIntersect16(valid, s, c, rh);
  }
};
template <>
struct Packet<8> {
  using RayHit = RTCRayHit8;
  static constexpr int kW = 4, kH = 2;
  static void Intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* rh) {
    rtcIntersect8(valid, s, c, rh);
  }
};
template <>
struct Packet<4> {
  using RayHit = RTCRayHit4;
  static constexpr int kW = 4, kH = 1;
  static void Intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* rh) {
    rtcIntersect4(valid, s, c, rh);
  }
};

// The valid lanes of a packet traced one by one with rtcIntersect1 (the
// single-ray kernels: RaycasterOptions::packet_width 1).
template <typename RayHitN>
void IntersectLanesSingly(int n, const int* valid, RTCScene s, RTCIntersectContext* c,
                          RayHitN* rh) {
  for (int i = 0; i < n; ++i) {
    if (!valid[i]) continue;
    RTCRayHit r;
    r.ray.org_x = rh->ray.org_x[i];
    r.ray.org_y = rh->ray.org_y[i];
    r.ray.org_z = rh->ray.org_z[i];
    r.ray.tnear = rh->ray.tnear[i];
    r.ray.dir_x = rh->ray.dir_x[i];
    r.ray.dir_y = rh->ray.dir_y[i];
    r.ray.dir_z = rh->ray.dir_z[i];
    r.ray.time = rh->ray.time[i];
    r.ray.tfar = rh->ray.tfar[i];
    r.ray.mask = rh->ray.mask[i];
    r.ray.id = rh->ray.id[i];
    r.ray.flags = rh->ray.flags[i];
    r.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    r.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(s, c, &r);
    rh->ray.tfar[i] = r.ray.tfar;
    rh->hit.Ng_x[i] = r.hit.Ng_x;
    rh->hit.Ng_y[i] = r.hit.Ng_y;
    rh->hit.Ng_z[i] = r.hit.Ng_z;
    rh->hit.u[i] = r.hit.u;
    rh->hit.v[i] = r.hit.v;
    rh->hit.primID[i] = r.hit.primID;
    rh->hit.geomID[i] = r.hit.geomID;
    rh->hit.instID[0][i] = r.hit.instID[0];
  }
}

// Ray directions ((u - cx)/fx, (v - cy)/fy, 1): with dz = 1 the hit distance
// tfar IS the depth z. Computed the same way in every pass so that a pixel
// gets the same ray in the full frame and in an object's amodal render.
// The components are tabulated once per pass over the pixel range it covers
// (a double division per lane would cost a fifth of the shading).
struct RayGen {
  int x0, y0;
  std::vector<float> dx, dy;
  RayGen(const Camera& c, int x_begin, int x_end, int y_begin, int y_end)
      : x0(x_begin), y0(y_begin) {
    for (int u = x_begin; u < x_end; ++u) dx.push_back(static_cast<float>((u - c.cx) / c.fx));
    for (int v = y_begin; v < y_end; ++v) dy.push_back(static_cast<float>((v - c.cy) / c.fy));
  }
  // Lanes past the end of a tile still get a ray (they are masked off), so
  // clamp to the table instead of reading past it.
  float Dx(int u) const { return dx[std::min<size_t>(u - x0, dx.size() - 1)]; }
  float Dy(int v) const { return dy[std::min<size_t>(v - y0, dy.size() - 1)]; }
};

// A pixel rectangle [x0, x1) x [y0, y1) cut into tiles of tile_w x tile
// pixels (tile_w 0 = square tiles).
struct TileGrid {
  int x0, y0, x1, y1, tile;
  int tile_w = 0;
  int tw() const { return tile_w ? tile_w : tile; }
  int nx() const { return (x1 - x0 + tw() - 1) / tw(); }
  int ny() const { return (y1 - y0 + tile - 1) / tile; }
  int count() const { return x1 > x0 && y1 > y0 ? nx() * ny() : 0; }
  // Tile t as [*tx0, *tx1) x [*ty0, *ty1).
  void Tile(int t, int* tx0, int* ty0, int* tx1, int* ty1) const {
    *tx0 = x0 + (t % nx()) * tw();
    *ty0 = y0 + (t / nx()) * tile;
    *tx1 = std::min(*tx0 + tw(), x1);
    *ty1 = std::min(*ty0 + tile, y1);
  }
};

// acos(a) = sqrt(1 - a) * poly(a) on [0, 1], |error| <= 2e-8 (Abramowitz &
// Stegun 4.4.46), Horner coefficients from the highest power. Shared by the
// SSE and AVX-512 shading so that both evaluate the same operations.
constexpr int kAcosPolyTerms = 8;
constexpr float kAcosPoly[kAcosPolyTerms] = {-0.0012624911f, 0.0066700901f,  -0.0170881256f,
                                             0.0308918810f,  -0.0501743046f, 0.0889789874f,
                                             -0.2145988016f, 1.5707963050f};

// Width in pixels of the AVX-512 full pass's tiles (RenderTiles16): the
// whole image up to kMaxBandWidth, so that the 4 image rows of a packet row
// are streamed out as long runs of whole 64-byte lines, partial lines only
// at the rows' ends (all outputs 12.1 -> 11.7 CPU ms per frame, min of 5
// alternating runs, against 128-pixel tiles); wider images use
// kBandWidth, 128 pixels, which still makes whole lines of 64-byte aligned
// rows (16-pixel tiles ~14.1 ms, 128 ~12.4). The staging band costs
// 38 bytes per pixel of width times 4 rows (~155 kB at 1024, in L2).
constexpr int kMaxBandWidth = 1024;
constexpr int kBandWidth = 128;

// want() for passes that trace every pixel of the grid from tnear 0.
struct AllPixels {
  float operator()(int, int) const { return 0.0f; }
};

// Where a packet's outputs go ({H, W} / {H, W, 3} images, null = not wanted).
struct PacketTargets {
  int width = 0;       // row stride in pixels
  int x0 = 0, y0 = 0;  // pixel stored at (0, 0)
  float* depth = nullptr;
  uint16_t* inst_map = nullptr;
  uint16_t* cat_map = nullptr;
  uint16_t* part_map = nullptr;
  float* nocs = nullptr;
  float* normals = nullptr;
  float* incidence = nullptr;
};

// Traces tiles [begin, end) of `grid` in packets of kW x kH pixels. A lane
// is traced when its pixel lies in the tile and want(u, v) >= 0, which is
// then the ray's tnear (a negative value skips the pixel); then
// on_packet(px, py, in_tile, valid, rayhit) sees the whole packet (lanes not
// traced keep geomID = RTC_INVALID_GEOMETRY_ID), so it can write misses too.
// A packet with no traced lane is skipped (on_packet is not called): the
// caller must already know the answer for its pixels. Rays carry `ray_mask`
// (Embree's geometry masks: AmodalRayMask); `single_rays` traces the lanes
// one by one (rtcIntersect1) instead of as a packet.
// The portable tracer (SSE ray set-up, one packet at a time); the AVX-512
// passes have their own (avx512_full_pass.cc, avx512_amodal.cc).
template <int N, typename Want, typename OnPacket>
void TraceTiles(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                Want&& want, OnPacket&& on_packet, unsigned ray_mask = 0xFFFFFFFFu,
                bool single_rays = false) {
  using P = Packet<N>;
  alignas(64) typename P::RayHit rh;
  alignas(64) int valid[N];
  alignas(64) int in_tile[N];
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  // Embree reads these and writes only tfar and the hit, so the fields that
  // are the same for every packet are set once.
  for (int i = 0; i < N; ++i) {
    rh.ray.org_x[i] = 0.0f;
    rh.ray.org_y[i] = 0.0f;
    rh.ray.org_z[i] = 0.0f;
    rh.ray.dir_z[i] = 1.0f;
    rh.ray.time[i] = 0.0f;
    rh.ray.mask[i] = ray_mask;
    rh.ray.id[i] = static_cast<unsigned>(i);
    rh.ray.flags[i] = 0;
  }
  for (int t = begin; t < end; ++t) {
    int tx0, ty0, tx1, ty1;
    grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
    for (int py = ty0; py < ty1; py += P::kH) {
      // One table look-up per row and column of the packet, not per lane.
      float dys[P::kH];
      for (int r = 0; r < P::kH; ++r) dys[r] = gen.Dy(py + r);
      for (int px = tx0; px < tx1; px += P::kW) {
        alignas(64) float tnear[N];
        bool any = false;
        for (int i = 0; i < N; ++i) {
          const int u = px + i % P::kW, v = py + i / P::kW;
          in_tile[i] = u < tx1 && v < ty1;
          tnear[i] = in_tile[i] ? want(u, v) : -1.0f;
          const bool ok = tnear[i] >= 0.0f;
          valid[i] = ok ? -1 : 0;
          any |= ok;
        }
        if (!any) continue;  // nothing to trace: the caller knows these pixels
        // One packet row (4 lanes) per SSE store: the scalar stores of the
        // ray set-up cost as much as the shading of a packet.
        static_assert(P::kW == 4, "rows of 4 lanes");
        const __m128 dx4 = _mm_setr_ps(gen.Dx(px), gen.Dx(px + 1), gen.Dx(px + 2), gen.Dx(px + 3));
        const __m128 inf4 = _mm_set1_ps(std::numeric_limits<float>::infinity());
        const __m128i invalid4 = _mm_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
        for (int i = 0; i < N; i += 4) {
          const __m128 lane_valid =
              _mm_castsi128_ps(_mm_load_si128(reinterpret_cast<const __m128i*>(valid + i)));
          _mm_store_ps(rh.ray.dir_x + i, dx4);
          _mm_store_ps(rh.ray.dir_y + i, _mm_set1_ps(dys[i / P::kW]));
          _mm_store_ps(rh.ray.tnear + i, _mm_and_ps(lane_valid, _mm_load_ps(tnear + i)));
          _mm_store_ps(rh.ray.tfar + i, inf4);
          _mm_store_si128(reinterpret_cast<__m128i*>(rh.hit.geomID + i), invalid4);
          _mm_store_si128(reinterpret_cast<__m128i*>(rh.hit.instID[0] + i), invalid4);
        }
        if (single_rays) {
          IntersectLanesSingly(N, valid, scene, &context, &rh);
        } else {
          P::Intersect(valid, scene, &context, &rh);
        }
        on_packet(px, py, in_tile, valid, rh);
      }
    }
  }
}

// For N lanes (N % 4 == 0), 4 at a time with SSE: normalize n, turn it to
// face the camera (n . d < 0) and set inc = acos(|n . d| / |d|), times hit
// (0 or 1). Zero normals stay zero. The same instructions run for every
// pixel whatever the thread count, so the result is reproducible.
template <int N>
void NormalizeAndIncidence(const float* dir_x, const float* dir_y, const float* hit, float* nx,
                           float* ny, float* nz, float* inc) {
  static_assert(N % 4 == 0, "SSE lanes");
  const __m128 one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps(), tiny = _mm_set1_ps(1e-30f);
  const __m128 sign_bit = _mm_set1_ps(-0.0f);
  for (int i = 0; i < N; i += 4) {
    __m128 x = _mm_load_ps(nx + i), y = _mm_load_ps(ny + i), z = _mm_load_ps(nz + i);
    const __m128 dx = _mm_loadu_ps(dir_x + i), dy = _mm_loadu_ps(dir_y + i);
    const __m128 len2 =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)), _mm_mul_ps(z, z));
    const __m128 inv = _mm_div_ps(one, _mm_sqrt_ps(_mm_max_ps(len2, tiny)));
    const __m128 dlen2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), one);
    const __m128 dinv = _mm_div_ps(one, _mm_sqrt_ps(dlen2));
    const __m128 dot = _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, dx), _mm_mul_ps(y, dy)), z);
    const __m128 c = _mm_mul_ps(_mm_mul_ps(dot, inv), dinv);
    // flip = -inv where c > 0, else inv
    const __m128 flip = _mm_xor_ps(inv, _mm_and_ps(_mm_cmpgt_ps(c, zero), sign_bit));
    x = _mm_mul_ps(x, flip);
    y = _mm_mul_ps(y, flip);
    z = _mm_mul_ps(z, flip);
    const __m128 a = _mm_min_ps(_mm_andnot_ps(sign_bit, c), one);
    // acos by kAcosPoly: std::acos per pixel costs as much as the ray itself.
    __m128 p = _mm_set1_ps(kAcosPoly[0]);
    for (int k = 1; k < kAcosPolyTerms; ++k) {
      p = _mm_add_ps(_mm_mul_ps(p, a), _mm_set1_ps(kAcosPoly[k]));
    }
    const __m128 angle = _mm_mul_ps(_mm_sqrt_ps(_mm_max_ps(_mm_sub_ps(one, a), zero)), p);
    _mm_store_ps(inc + i, _mm_mul_ps(angle, _mm_load_ps(hit + i)));
    _mm_store_ps(nx + i, x);
    _mm_store_ps(ny + i, y);
    _mm_store_ps(nz + i, z);
  }
}

// Stores 4 pixels' (x, y, z) given as SoA lanes interleaved, as the {H, W, 3}
// images hold them: x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3. Three vector
// stores instead of twelve scalar ones (the frame's stores are the cost).
inline void StoreXyz4(float* dst, __m128 x, __m128 y, __m128 z) {
  const __m128 xy_lo = _mm_unpacklo_ps(x, y);                          // x0 y0 x1 y1
  const __m128 xy_hi = _mm_unpackhi_ps(x, y);                          // x2 y2 x3 y3
  const __m128 a = _mm_shuffle_ps(z, x, _MM_SHUFFLE(1, 1, 0, 0));      // z0 z0 x1 x1
  const __m128 b = _mm_shuffle_ps(y, z, _MM_SHUFFLE(1, 1, 1, 1));      // y1 y1 z1 z1
  const __m128 c = _mm_shuffle_ps(z, xy_hi, _MM_SHUFFLE(3, 2, 3, 2));  // z2 z3 x3 y3
  _mm_storeu_ps(dst, _mm_shuffle_ps(xy_lo, a, _MM_SHUFFLE(2, 0, 1, 0)));
  _mm_storeu_ps(dst + 4, _mm_shuffle_ps(b, xy_hi, _MM_SHUFFLE(1, 0, 2, 0)));
  _mm_storeu_ps(dst + 8, _mm_shuffle_ps(c, c, _MM_SHUFFLE(1, 3, 2, 0)));
}

}  // namespace rbpsim::renderer
