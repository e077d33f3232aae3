// The only file that includes Embree. Layout: mesh storage (one Embree scene
// per mesh, so it can be instanced), per-frame instance scenes, a packet
// tracer templated on the packet width, and the three passes of a frame
// (visible surface, per-object counts, amodal masks).

#include "renderer/raycaster.h"

// GCC 12's AVX-512 intrinsics start from _mm512_undefined_ps() and warn about
// it when inlined (a known false positive in its headers).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop

#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <pmmintrin.h>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <xmmintrin.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <type_traits>

#include "core/error.h"
#include "renderer/primitive_meshes.h"

namespace rbpsim::renderer {
namespace {

// Sets flush-to-zero and denormals-are-zero for the current thread (Embree's
// CPU recommendation: denormals slow traversal) and restores MXCSR on exit.
class FlushDenormalsScope {
 public:
  FlushDenormalsScope() : saved_(_mm_getcsr()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~FlushDenormalsScope() { _mm_setcsr(saved_); }

 private:
  unsigned int saved_;
};

void EmbreeError(void* /*user*/, RTCError code, const char* message) {
  spdlog::error("embree error {}: {}", static_cast<int>(code), message ? message : "");
}

RTCBuildQuality ToEmbree(BuildQuality q) {
  switch (q) {
    case BuildQuality::kLow: return RTC_BUILD_QUALITY_LOW;
    case BuildQuality::kMedium: return RTC_BUILD_QUALITY_MEDIUM;
    case BuildQuality::kHigh: return RTC_BUILD_QUALITY_HIGH;
  }
  return RTC_BUILD_QUALITY_MEDIUM;
}

const char* Name(BuildQuality q) {
  switch (q) {
    case BuildQuality::kLow: return "low";
    case BuildQuality::kMedium: return "medium";
    case BuildQuality::kHigh: return "high";
  }
  return "?";
}

// Releases an Embree scene at the end of a frame.
struct SceneHandle {
  RTCScene scene = nullptr;
  SceneHandle() = default;
  explicit SceneHandle(RTCScene s) : scene(s) {}
  SceneHandle(SceneHandle&& o) noexcept : scene(o.scene) { o.scene = nullptr; }
  SceneHandle& operator=(SceneHandle&& o) noexcept {
    std::swap(scene, o.scene);
    return *this;
  }
  SceneHandle(const SceneHandle&) = delete;
  ~SceneHandle() {
    if (scene) rtcReleaseScene(scene);
  }
};

// A stored mesh: an Embree scene holding one triangle geometry (geomID 0),
// which instances reference. Vertex and index buffers are Embree-owned (they
// carry the padding Embree's SIMD loads need) and read back for shading.
struct MeshRecord {
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  float* vertices = nullptr;         // 3 floats per vertex
  const uint32_t* indices = nullptr;  // 3 per face
  size_t num_vertices = 0;
  size_t num_faces = 0;
  std::vector<float> face_normals;  // 3 per face, unit; 0 for degenerate faces
  std::vector<uint16_t> parts;      // per face, or empty
  std::vector<int32_t> part_plus1;  // parts + 1 as 32-bit lanes, or empty
  // Per face, one 64-byte line for the AVX-512 shading's gathers (all of a
  // hit's data in one cache line, no vertex-index indirection): a (3 floats),
  // b - a (3), c - a (3), face normal (3), part + 1 (int32 bits, 0 = none), 3 unused.
  static constexpr int kRecord = 16;
  std::vector<float> record_storage;
  float* face_records = nullptr;  // 64-byte aligned, inside record_storage
  int num_parts = 0;
  Vec3f lo = Vec3f::Zero(), hi = Vec3f::Zero();

  void RecomputeNormalsAndBounds() {
    face_normals.assign(3 * num_faces, 0.0f);
    for (size_t f = 0; f < num_faces; ++f) {
      const float* a = vertices + 3 * indices[3 * f];
      const float* b = vertices + 3 * indices[3 * f + 1];
      const float* c = vertices + 3 * indices[3 * f + 2];
      const Vec3d e1(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
      const Vec3d e2(c[0] - a[0], c[1] - a[1], c[2] - a[2]);
      const Vec3d n = e1.cross(e2);
      const double len = n.norm();
      if (len > 0.0) {
        for (int k = 0; k < 3; ++k) face_normals[3 * f + k] = static_cast<float>(n[k] / len);
      }
    }
    record_storage.assign(kRecord * num_faces + kRecord, 0.0f);
    face_records = reinterpret_cast<float*>(
        (reinterpret_cast<uintptr_t>(record_storage.data()) + 63) & ~uintptr_t{63});
    for (size_t f = 0; f < num_faces; ++f) {
      const float* a = vertices + 3 * indices[3 * f];
      const float* b = vertices + 3 * indices[3 * f + 1];
      const float* c = vertices + 3 * indices[3 * f + 2];
      float* r = face_records + kRecord * f;
      for (int k = 0; k < 3; ++k) {
        r[k] = a[k];
        r[3 + k] = b[k] - a[k];  // the same float subtraction as the per-pixel code
        r[6 + k] = c[k] - a[k];
        r[9 + k] = face_normals[3 * f + k];
      }
      const int32_t part = part_plus1.empty() ? 0 : part_plus1[f];
      std::memcpy(r + 12, &part, sizeof(part));
    }
    lo = hi = Vec3f(vertices[0], vertices[1], vertices[2]);
    for (size_t i = 0; i < num_vertices; ++i) {
      const Vec3f v(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  }
};

// What a hit on instance geomID i means, for one frame.
struct InstanceInfo {
  const MeshRecord* mesh = nullptr;
  int object_index = -1;  // -1 = support geometry
  uint16_t instance_id = 0;
  uint16_t category_id = 0;
  Mat3f normal_from_mesh;  // inverse transpose of the linear part (up to scale)
  bool flat = false;       // support plane: one normal for every face
  Vec3f flat_normal = Vec3f::Zero();
  Mat3f linear;            // camera_from_mesh linear part (R * scale)
  Vec3f translation;
};

// 16-wide (4x4 pixels) or 8-wide (4x2) packets.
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

// Traces tiles [begin, end) of `grid` in packets of kW x kH pixels. A lane
// is traced when its pixel lies in the tile and want(u, v) >= 0, which is
// then the ray's tnear (a negative value skips the pixel); then
// on_packet(px, py, in_tile, valid, rayhit) sees the whole packet (lanes not
// traced keep geomID = RTC_INVALID_GEOMETRY_ID), so it can write misses too.
// A packet with no traced lane is skipped (on_packet is not called): the
// caller must already know the answer for its pixels.
// Defined with the AVX-512 code below (target attribute, run-time dispatch).
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) void SetupRays16AndInTile(
    RTCRayHit16* rh, int* valid_out, int* in_tile_out, __mmask16 valid, __mmask16 in_tile,
    __m128 dx4, float dy0, float dy1, float dy2, float dy3, const float* tnear);

// A want() with a 16-lane Want16(px, py, in_tile, tnear_out) -> lanes.
template <typename T, typename = void>
struct HasWant16 : std::false_type {};
template <typename T>
struct HasWant16<T, std::void_t<decltype(T::kVector16)>> : std::true_type {};

// Width in pixels of the AVX-512 full pass's tiles (RenderTiles16): rows of
// 128 pixels make whole 64-byte lines for the streaming stores of every
// image (measured: 16-pixel rows ~14.1, 128 ~12.4 CPU ms per frame).
constexpr int kBandWidth = 128;

// Packets traced before they are shaded (TraceTiles16).
#ifndef RBPSIM_TRACE_BATCH16
#define RBPSIM_TRACE_BATCH16 32
#endif
constexpr int kTraceBatch16 = RBPSIM_TRACE_BATCH16;

// want() for passes that trace every pixel of the grid from tnear 0.
struct AllPixels {
  float operator()(int, int) const { return 0.0f; }
};

// TraceTiles for 16-wide packets with AVX-512 ray set-up, in batches: the
// packets of a batch are traced one after another and only then shaded
// (on_packet), in trace order. Why: Embree writes the hits with masked
// stores, which cannot be forwarded to the shading's loads; read right after
// the trace, each such load waited until every older store, including the
// previous packet's cache-missing image stores, had reached the cache. A
// batch later those stores have long drained.
template <typename Want, typename OnPacket>
void TraceTiles16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                  Want&& want, OnPacket&& on_packet) {
  constexpr int kBatch = kTraceBatch16;
  struct alignas(64) Slot {
    RTCRayHit16 rh;
    int valid[16];
    int in_tile[16];
    int px, py;
  };
  std::vector<Slot> slots(kBatch);  // ~1.6 kB each: on the heap, not the TBB task's stack
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  // Embree reads these and writes only tfar and the hit, so the fields that
  // are the same for every packet are set once.
  for (Slot& slot : slots) {
    for (int i = 0; i < 16; ++i) {
      slot.rh.ray.org_x[i] = 0.0f;
      slot.rh.ray.org_y[i] = 0.0f;
      slot.rh.ray.org_z[i] = 0.0f;
      slot.rh.ray.dir_z[i] = 1.0f;
      slot.rh.ray.time[i] = 0.0f;
      slot.rh.ray.mask[i] = 0xFFFFFFFFu;
      slot.rh.ray.id[i] = static_cast<unsigned>(i);
      slot.rh.ray.flags[i] = 0;
    }
  }
  int queued = 0;
  auto flush = [&] {
    for (int j = 0; j < queued; ++j) {
      const Slot& slot = slots[j];
      on_packet(slot.px, slot.py, slot.in_tile, slot.valid, slot.rh);
    }
    queued = 0;
  };
  for (int t = begin; t < end; ++t) {
    int tx0, ty0, tx1, ty1;
    grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
    for (int py = ty0; py < ty1; py += 4) {
      const float dy0 = gen.Dy(py), dy1 = gen.Dy(py + 1), dy2 = gen.Dy(py + 2),
                  dy3 = gen.Dy(py + 3);
      const int rows = std::min(ty1 - py, 4);
      for (int px = tx0; px < tx1; px += 4) {
        // Lane i is pixel (px + i % 4, py + i / 4).
        const int cols = std::min(tx1 - px, 4);
        unsigned in_mask = 0;
        for (int r = 0; r < rows; ++r) in_mask |= ((1u << cols) - 1) << (4 * r);
        __mmask16 valid_mask = static_cast<__mmask16>(in_mask);
        alignas(64) float tnear[16];
        const float* tnear_ptr = nullptr;
        if constexpr (HasWant16<std::decay_t<Want>>::value) {
          valid_mask = want.Want16(px, py, static_cast<__mmask16>(in_mask), tnear);
          if (!valid_mask) continue;  // nothing to trace: the caller knows these pixels
          tnear_ptr = tnear;
        } else if constexpr (!std::is_same_v<std::decay_t<Want>, AllPixels>) {
          valid_mask = 0;
          for (int i = 0; i < 16; ++i) {
            tnear[i] = -1.0f;
            if (!((in_mask >> i) & 1)) continue;
            tnear[i] = want(px + i % 4, py + i / 4);
            if (tnear[i] >= 0.0f) valid_mask |= static_cast<__mmask16>(1u << i);
          }
          if (!valid_mask) continue;  // nothing to trace: the caller knows these pixels
          tnear_ptr = tnear;
        }
        Slot& slot = slots[queued++];
        slot.px = px;
        slot.py = py;
        SetupRays16AndInTile(&slot.rh, slot.valid, slot.in_tile, valid_mask,
                             static_cast<__mmask16>(in_mask),
                             _mm_setr_ps(gen.Dx(px), gen.Dx(px + 1), gen.Dx(px + 2),
                                         gen.Dx(px + 3)),
                             dy0, dy1, dy2, dy3, tnear_ptr);
        rtcIntersect16(slot.valid, scene, &context, &slot.rh);
        if (queued == kBatch) flush();
      }
    }
  }
  flush();
}

// The amodal pass's tracing with 16-wide packets: the lanes that want()
// selects are packed, in pixel order within each tile, into dense packets
// (a box's unknown pixels are sparse: ~6 of 16 lanes per packet), so Embree
// traces a third as many packets. Each ray is the pixel's own (same
// direction and tnear as unpacked), and packing never crosses a tile, so the
// result does not depend on how TBB splits the tiles. on_hit(u, v, rayhit,
// lane) is called for every traced pixel.
template <typename Want16T, typename OnHit>
void TraceAmodal16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                   const Want16T& want, OnHit&& on_hit) {
  constexpr int kBatch = 8;  // packets traced before their hits are read (see TraceTiles16)
  struct alignas(64) Slot {
    RTCRayHit16 rh;
    int valid[16];
    int u[16], v[16];
    int lanes;
  };
  std::vector<Slot> slots(kBatch);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (Slot& slot : slots) {
    for (int i = 0; i < 16; ++i) {
      slot.rh.ray.org_x[i] = 0.0f;
      slot.rh.ray.org_y[i] = 0.0f;
      slot.rh.ray.org_z[i] = 0.0f;
      slot.rh.ray.dir_z[i] = 1.0f;
      slot.rh.ray.time[i] = 0.0f;
      slot.rh.ray.mask[i] = 0xFFFFFFFFu;
      slot.rh.ray.id[i] = static_cast<unsigned>(i);
      slot.rh.ray.flags[i] = 0;
    }
  }
  int queued = 0;   // slots traced, hits not read yet
  int filling = 0;  // lanes of slots[queued] set up so far
  auto flush = [&] {
    for (int j = 0; j < queued; ++j) {
      const Slot& slot = slots[j];
      for (int i = 0; i < slot.lanes; ++i) on_hit(slot.u[i], slot.v[i], slot.rh, i);
    }
    queued = 0;
  };
  auto emit = [&] {  // trace slots[queued] with its `filling` lanes
    if (!filling) return;
    Slot& slot = slots[queued];
    for (int i = 0; i < 16; ++i) {
      slot.valid[i] = i < filling ? -1 : 0;
      slot.rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
      slot.rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      slot.rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
      if (i >= filling) {  // unused lanes: a finite ray, masked off
        slot.rh.ray.dir_x[i] = slot.rh.ray.dir_x[0];
        slot.rh.ray.dir_y[i] = slot.rh.ray.dir_y[0];
        slot.rh.ray.tnear[i] = 0.0f;
      }
    }
    slot.lanes = filling;
    rtcIntersect16(slot.valid, scene, &context, &slot.rh);
    filling = 0;
    if (++queued == kBatch) flush();
  };
  for (int t = begin; t < end; ++t) {
    int tx0, ty0, tx1, ty1;
    grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
    for (int py = ty0; py < ty1; py += 4) {
      const int rows = std::min(ty1 - py, 4);
      for (int px = tx0; px < tx1; px += 4) {
        const int cols = std::min(tx1 - px, 4);
        unsigned in_mask = 0;
        for (int r = 0; r < rows; ++r) in_mask |= ((1u << cols) - 1) << (4 * r);
        alignas(64) float tnear[16];
        const unsigned lanes = want.Want16(px, py, static_cast<__mmask16>(in_mask), tnear);
        for (unsigned b = lanes; b; b &= b - 1) {
          const int i = __builtin_ctz(b);
          Slot& slot = slots[queued];
          const int u = px + i % 4, v = py + i / 4;
          slot.u[filling] = u;
          slot.v[filling] = v;
          slot.rh.ray.dir_x[filling] = gen.Dx(u);
          slot.rh.ray.dir_y[filling] = gen.Dy(v);
          slot.rh.ray.tnear[filling] = tnear[i];
          if (++filling == 16) emit();
        }
      }
    }
    emit();  // packets never span two tiles
  }
  flush();
}

template <int N, typename Want, typename OnPacket>
void TraceTiles(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                bool avx512, Want&& want, OnPacket&& on_packet) {
  if constexpr (N == 16) {
    if (avx512) {
      TraceTiles16(scene, gen, grid, begin, end, want, on_packet);
      return;
    }
  }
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
    rh.ray.mask[i] = 0xFFFFFFFFu;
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
        const __m128 dx4 =
            _mm_setr_ps(gen.Dx(px), gen.Dx(px + 1), gen.Dx(px + 2), gen.Dx(px + 3));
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
        P::Intersect(valid, scene, &context, &rh);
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
    // acos(a) = sqrt(1 - a) * poly(a) on [0, 1], |error| <= 2e-8 (Abramowitz &
    // Stegun 4.4.46); std::acos per pixel costs as much as the ray itself.
    __m128 p = _mm_set1_ps(-0.0012624911f);
    p = _mm_add_ps(_mm_mul_ps(p, a), _mm_set1_ps(0.0066700901f));
    p = _mm_add_ps(_mm_mul_ps(p, a), _mm_set1_ps(-0.0170881256f));
    p = _mm_add_ps(_mm_mul_ps(p, a), _mm_set1_ps(0.0308918810f));
    p = _mm_add_ps(_mm_mul_ps(p, a), _mm_set1_ps(-0.0501743046f));
    p = _mm_add_ps(_mm_mul_ps(p, a), _mm_set1_ps(0.0889789874f));
    p = _mm_add_ps(_mm_mul_ps(p, a), _mm_set1_ps(-0.2145988016f));
    p = _mm_add_ps(_mm_mul_ps(p, a), _mm_set1_ps(1.5707963050f));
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
  const __m128 xy_lo = _mm_unpacklo_ps(x, y);                         // x0 y0 x1 y1
  const __m128 xy_hi = _mm_unpackhi_ps(x, y);                         // x2 y2 x3 y3
  const __m128 a = _mm_shuffle_ps(z, x, _MM_SHUFFLE(1, 1, 0, 0));     // z0 z0 x1 x1
  const __m128 b = _mm_shuffle_ps(y, z, _MM_SHUFFLE(1, 1, 1, 1));     // y1 y1 z1 z1
  const __m128 c = _mm_shuffle_ps(z, xy_hi, _MM_SHUFFLE(3, 2, 3, 2)); // z2 z3 x3 y3
  _mm_storeu_ps(dst, _mm_shuffle_ps(xy_lo, a, _MM_SHUFFLE(2, 0, 1, 0)));
  _mm_storeu_ps(dst + 4, _mm_shuffle_ps(b, xy_hi, _MM_SHUFFLE(1, 0, 2, 0)));
  _mm_storeu_ps(dst + 8, _mm_shuffle_ps(c, c, _MM_SHUFFLE(1, 3, 2, 0)));
}

// Convex hull (counter-clockwise in image coordinates, Andrew's monotone
// chain) of a few points; fewer than 3 distinct points give a degenerate hull
// that HullTest does not prune with.
std::vector<Vec2d> ConvexHull(std::vector<Vec2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Vec2d& a, const Vec2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Vec2d& o, const Vec2d& a, const Vec2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Vec2d> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
  return hull;
}

// The hull as edge lines n . p + c >= 0 inside, |n| = 1, so the test per
// pixel is a few multiply-adds. A pixel centre passes within 1 pixel of the
// hull (a margin for float rounding of the projection; the ray decides).
struct HullTest {
  std::vector<Vec3d> edges;  // (nx, ny, c)
  explicit HullTest(const std::vector<Vec2d>& hull) {
    if (hull.size() < 3) return;  // degenerate: no pruning
    for (size_t i = 0; i < hull.size(); ++i) {
      const Vec2d& a = hull[i];
      const Vec2d e = hull[(i + 1) % hull.size()] - a;
      const double len = e.norm();
      if (!(len > 0.0)) continue;
      const Vec2d n(-e.y() / len, e.x() / len);
      edges.emplace_back(n.x(), n.y(), -n.dot(a));
    }
  }
  bool Inside(int u, int v) const {
    for (const Vec3d& e : edges) {
      if (e.x() * u + e.y() * v + e.z() < -1.0) return false;
    }
    return true;
  }
  // The pixels u in [u_begin, u_end) of row v that pass Inside, as [*lo, *hi]
  // (empty when *lo > *hi). Each edge test is monotone in u (rounding is
  // monotone), so they form one interval: the edges give it up to rounding,
  // widened by a pixel, and Inside trims it to the exact one. Same set as
  // calling Inside per pixel, at a few calls per row.
  void RowSpan(int v, int u_begin, int u_end, int* lo, int* hi) const {
    double a = u_begin - 1.0, b = u_end;
    for (const Vec3d& e : edges) {
      const double rest = -1.0 - (e.y() * v + e.z());  // inside: e.x * u >= rest
      if (e.x() > 0.0) {
        a = std::max(a, std::ceil(rest / e.x()) - 1.0);
      } else if (e.x() < 0.0) {
        b = std::min(b, std::floor(rest / e.x()) + 1.0);
      } else if (rest > 0.0) {
        a = b;  // this edge rejects the whole row
      }
    }
    *lo = static_cast<int>(std::max<double>(a, u_begin));
    *hi = static_cast<int>(std::min<double>(b, u_end - 1));
    while (*lo <= *hi && !Inside(*lo, v)) ++*lo;
    while (*hi >= *lo && !Inside(*hi, v)) --*hi;
  }
};

// Per-task visible-pixel statistics, merged under a lock at the end of each
// task. Sums, minima and maxima do not depend on the merge order, so the
// result is the same whatever the thread count.
struct VisibleStats {
  std::vector<int64_t> count;
  std::vector<int> x0, y0, x1, y1;
  std::vector<int64_t> parts;  // flattened: part_offset[k] + label

  VisibleStats(size_t objects, size_t total_parts)
      : count(objects, 0),
        x0(objects, std::numeric_limits<int>::max()),
        y0(objects, std::numeric_limits<int>::max()),
        x1(objects, -1),
        y1(objects, -1),
        parts(total_parts, 0) {}
  void Add(int k, int u, int v) {
    ++count[k];
    x0[k] = std::min(x0[k], u);
    y0[k] = std::min(y0[k], v);
    x1[k] = std::max(x1[k], u);
    y1[k] = std::max(y1[k], v);
  }
  // n pixels whose bbox is [u0, u1] x [v0, v1] (a packet wholly on object k).
  void AddBox(int k, int n, int u0, int v0, int u1, int v1) {
    count[k] += n;
    x0[k] = std::min(x0[k], u0);
    y0[k] = std::min(y0[k], v0);
    x1[k] = std::max(x1[k], u1);
    y1[k] = std::max(y1[k], v1);
  }
  void Merge(const VisibleStats& o) {
    for (size_t k = 0; k < count.size(); ++k) {
      count[k] += o.count[k];
      x0[k] = std::min(x0[k], o.x0[k]);
      y0[k] = std::min(y0[k], o.y0[k]);
      x1[k] = std::max(x1[k], o.x1[k]);
      y1[k] = std::max(y1[k], o.y1[k]);
    }
    for (size_t i = 0; i < parts.size(); ++i) parts[i] += o.parts[i];
  }
};

// ---- 16-wide packets in AVX-512 registers -------------------------------
// Used only where the CPU has AVX-512 F/BW/DQ/VL (checked at run time), so the
// rest of the file keeps the baseline ISA. Why registers: the packet arrays
// used to be written lane by lane and read back as vectors (by this code and
// by Embree's 64-byte loads); such a load cannot be forwarded from the
// smaller stores and waits until every older store has reached the cache,
// including the frame's cache-missing image stores, so the frame stores ended
// up serialised with the ray set-up (~4 ms of a 640x480 frame). The
// arithmetic per lane is the same IEEE operations in the same order as the
// SSE code (no FMA: -ffp-contract=off), so the frames are bit-identical.
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512dq,avx512vl")

// The ray fields of a 16-wide packet, one 64-byte store each (Embree reads
// them with 64-byte loads), and the in-tile flags. Lanes in `valid` are
// traced from tnear (null = 0).
void SetupRays16AndInTile(RTCRayHit16* rh, int* valid_out, int* in_tile_out, __mmask16 valid,
                          __mmask16 in_tile, __m128 dx4, float dy0, float dy1, float dy2,
                          float dy3, const float* tnear) {
  const __m512 dx = _mm512_broadcast_f32x4(dx4);
  const __m512 dy = _mm512_permutexvar_ps(
      _mm512_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3),
      _mm512_castps128_ps512(_mm_setr_ps(dy0, dy1, dy2, dy3)));
  const __m512i invalid = _mm512_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  _mm512_store_si512(valid_out, _mm512_movm_epi32(valid));
  _mm512_store_si512(in_tile_out, _mm512_movm_epi32(in_tile));
  _mm512_store_ps(rh->ray.dir_x, dx);
  _mm512_store_ps(rh->ray.dir_y, dy);
  _mm512_store_ps(rh->ray.tnear,
                  tnear ? _mm512_maskz_loadu_ps(valid, tnear) : _mm512_setzero_ps());
  _mm512_store_ps(rh->ray.tfar, _mm512_set1_ps(std::numeric_limits<float>::infinity()));
  _mm512_store_si512(rh->hit.geomID, invalid);
  _mm512_store_si512(rh->hit.instID[0], invalid);
}

// The lanes whose in_tile flag (written by SetupRays16AndInTile) is set.
__mmask16 InTileMask16(const int* in_tile) {
  return _mm512_test_epi32_mask(_mm512_load_si512(in_tile), _mm512_load_si512(in_tile));
}

// NormalizeAndIncidence on 16 lanes: the same operations as the SSE version.
void NormalizeAndIncidence16(__m512 dx, __m512 dy, __m512* nx, __m512* ny, __m512* nz,
                             __m512* inc) {
  const __m512 one = _mm512_set1_ps(1.0f), zero = _mm512_setzero_ps();
  const __m512 tiny = _mm512_set1_ps(1e-30f);
  __m512 x = *nx, y = *ny, z = *nz;
  const __m512 len2 =
      _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(x, x), _mm512_mul_ps(y, y)), _mm512_mul_ps(z, z));
  const __m512 inv = _mm512_div_ps(one, _mm512_sqrt_ps(_mm512_max_ps(len2, tiny)));
  const __m512 dlen2 =
      _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), one);
  const __m512 dinv = _mm512_div_ps(one, _mm512_sqrt_ps(dlen2));
  const __m512 dot = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(x, dx), _mm512_mul_ps(y, dy)), z);
  const __m512 c = _mm512_mul_ps(_mm512_mul_ps(dot, inv), dinv);
  const __mmask16 facing_away = _mm512_cmp_ps_mask(c, zero, _CMP_GT_OQ);
  const __m512 flip = _mm512_mask_sub_ps(inv, facing_away, zero, inv);  // -inv exactly
  *nx = _mm512_mul_ps(x, flip);
  *ny = _mm512_mul_ps(y, flip);
  *nz = _mm512_mul_ps(z, flip);
  const __m512 a = _mm512_min_ps(_mm512_abs_ps(c), one);
  __m512 p = _mm512_set1_ps(-0.0012624911f);
  p = _mm512_add_ps(_mm512_mul_ps(p, a), _mm512_set1_ps(0.0066700901f));
  p = _mm512_add_ps(_mm512_mul_ps(p, a), _mm512_set1_ps(-0.0170881256f));
  p = _mm512_add_ps(_mm512_mul_ps(p, a), _mm512_set1_ps(0.0308918810f));
  p = _mm512_add_ps(_mm512_mul_ps(p, a), _mm512_set1_ps(-0.0501743046f));
  p = _mm512_add_ps(_mm512_mul_ps(p, a), _mm512_set1_ps(0.0889789874f));
  p = _mm512_add_ps(_mm512_mul_ps(p, a), _mm512_set1_ps(-0.2145988016f));
  p = _mm512_add_ps(_mm512_mul_ps(p, a), _mm512_set1_ps(1.5707963050f));
  *inc = _mm512_mul_ps(_mm512_sqrt_ps(_mm512_max_ps(_mm512_sub_ps(one, a), zero)), p);
}

// The amodal pass's want() (AmodalPass) for the 16 lanes of a packet at
// (px, py), from the full frame's depth and instance maps and the hull spans
// of the box rows: the lanes to trace, with their tnear in *tnear_out (one
// 64-byte store). Same decisions and the same float product as the scalar
// version, a few vector operations instead of 16 branchy calls.
struct AmodalWant16 {
  static constexpr bool kVector16 = true;
  int w = 0, h = 0;
  const float* depth = nullptr;
  const uint16_t* inst_map = nullptr;
  uint16_t id = 0;
  float z_beyond = 0.0f;
  int by0 = 0;
  const int* span_lo = nullptr;  // per box row
  const int* span_hi = nullptr;
  // The ray through the mesh bbox: ray directions, and the ray in mesh units
  // (origin o, direction d_mesh = m * (dx, dy, 1)) against the bbox widened
  // by a margin, [lo, hi]. bounded = false: no box test.
  const RayGen* gen = nullptr;
  bool bounded = false;
  float m[3][3] = {};
  float o[3] = {}, lo[3] = {}, hi[3] = {};

  __mmask16 Want16(int px, int py, __mmask16 in_tile, float* tnear_out) const {
    __mmask16 hull = 0, image = 0;
    __m512 d = _mm512_setzero_ps();
    __m256i inst = _mm256_setzero_si256();
    for (int r = 0; r < 4; ++r) {
      const unsigned row_bits = (in_tile >> (4 * r)) & 0xF;
      if (!row_bits) continue;
      const int v = py + r;
      const int lo = std::max(span_lo[v - by0], px), hi = std::min(span_hi[v - by0], px + 3);
      if (lo > hi) continue;  // the row misses the hull
      const unsigned row_hull = (((2u << (hi - px)) - 1) & ~((1u << (lo - px)) - 1)) & row_bits;
      hull |= static_cast<__mmask16>(row_hull << (4 * r));
      if (v < 0 || v >= h) continue;
      const int ulo = std::max(lo, 0), uhi = std::min(hi, w - 1);
      if (ulo > uhi) continue;
      const unsigned row_image =
          (((2u << (uhi - px)) - 1) & ~((1u << (ulo - px)) - 1)) & row_hull;
      const __mmask16 img = static_cast<__mmask16>(row_image << (4 * r));
      image |= img;
      // Lane 4r + c reads pixel (px + c, v): masked loads from a base moved
      // back by 4r lanes (masked-off lanes are not read).
      const ptrdiff_t p = static_cast<ptrdiff_t>(v) * w + px - 4 * r;
      d = _mm512_mask_loadu_ps(d, img, depth + p);
      inst = _mm256_mask_loadu_epi16(inst, img, inst_map + p);
    }
    if (!hull) {
      return 0;
    }
    const __m512 tnear = _mm512_mul_ps(d, _mm512_set1_ps(1.0f - 1e-5f));
    __mmask16 seen = _mm512_cmp_ps_mask(d, _mm512_setzero_ps(), _CMP_GT_OQ) &
                     _mm256_cmpneq_epi16_mask(inst, _mm256_set1_epi16(static_cast<short>(id))) &
                     _mm512_cmp_ps_mask(tnear, _mm512_set1_ps(z_beyond), _CMP_NGT_UQ);
    __mmask16 box = hull;
    if (bounded && (hull & (seen | ~image))) {
      // Ray parameter t (= depth z) where the ray is inside the widened
      // bbox, [t_in, t_out]. The object lies in the bbox, so a ray that
      // misses the box misses it, and where the full frame saw geometry
      // beyond t_out the object is not on the ray either (the frame would
      // have hit it first): known misses. The margins (1e-3 of the bbox
      // diagonal, 1e-4 relative on t) dwarf the float rounding of this test
      // and of Embree's instance transform, so only provable misses go.
      const __m512 dx = _mm512_broadcast_f32x4(
          _mm_setr_ps(gen->Dx(px), gen->Dx(px + 1), gen->Dx(px + 2), gen->Dx(px + 3)));
      const __m512 dy = _mm512_permutexvar_ps(
          _mm512_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3),
          _mm512_castps128_ps512(
              _mm_setr_ps(gen->Dy(py), gen->Dy(py + 1), gen->Dy(py + 2), gen->Dy(py + 3))));
      __m512 t_in = _mm512_setzero_ps();
      __m512 t_out = _mm512_set1_ps(std::numeric_limits<float>::infinity());
      for (int k = 0; k < 3; ++k) {
        const __m512 dk = _mm512_add_ps(
            _mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(m[k][0]), dx),
                          _mm512_mul_ps(_mm512_set1_ps(m[k][1]), dy)),
            _mm512_set1_ps(m[k][2]));
        // 1 / d with d = 0 taken as a tiny signed value: no 0 * inf NaN below.
        const __m512 tiny = _mm512_set1_ps(1e-30f);
        const __m512 dsafe = _mm512_mask_blend_ps(
            _mm512_cmp_ps_mask(_mm512_abs_ps(dk), tiny, _CMP_LT_OQ), dk, tiny);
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
};

// The amodal pass's per-box bookkeeping, 32 pixels per step (integer work:
// the same results as the scalar loops).
// hit_row[u] = part_row[u] (or 1 without parts) where inst_row[u] == id, u in [u0, u1).
void FillKnownHits16(const uint16_t* inst_row, const uint16_t* part_row, uint16_t* hit_row,
                     int u0, int u1, uint16_t id) {
  const __m512i id_v = _mm512_set1_epi16(static_cast<short>(id));
  const __m512i one = _mm512_set1_epi16(1);
  for (int u = u0; u < u1; u += 32) {
    const __mmask32 range = u1 - u >= 32 ? ~__mmask32{0} : (__mmask32{1} << (u1 - u)) - 1;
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
    const __mmask32 range = n - i >= 32 ? ~__mmask32{0} : (__mmask32{1} << (n - i)) - 1;
    const __m512i v = _mm512_maskz_loadu_epi16(range, row + i);
    const __mmask32 hit = _mm512_test_epi16_mask(v, v);
    if (!hit) continue;
    *count += __builtin_popcount(hit);
    if (*first < 0) *first = i + __builtin_ctz(hit);
    *last = i + 31 - __builtin_clz(hit);
    if (mask_row) _mm256_mask_storeu_epi8(mask_row + i, hit, ones);
    for (int p = 1; p <= num_parts; ++p) {
      const __m512i label = _mm512_set1_epi16(static_cast<short>(p));
      part_count[p - 1] += __builtin_popcount(_mm512_mask_cmpeq_epi16_mask(hit, v, label));
    }
  }
}

// Row r (lanes 4r..4r+3) of a 16-lane register.
template <int R>
__m128 Row(__m512 v) {
  return _mm512_extractf32x4_ps(v, R);
}

// Where a packet's outputs go ({H, W} / {H, W, 3} images, null = not wanted).
struct PacketTargets {
  int width = 0;   // row stride in pixels
  int x0 = 0, y0 = 0;  // pixel stored at (0, 0)
  float* depth = nullptr;
  uint16_t* inst_map = nullptr;
  uint16_t* cat_map = nullptr;
  uint16_t* part_map = nullptr;
  float* nocs = nullptr;
  float* normals = nullptr;
  float* incidence = nullptr;
};

// Stores one packet (4x4 pixels at px, py) from registers; labels as 16
// uint16 lanes. Lanes outside the tile (a ragged image edge) are skipped.
void StorePacket16(const PacketTargets& t, int px, int py, __mmask16 in_tile, __m512 z,
                   __m256i inst, __m256i cat, __m256i part, const __m512* nocs, __m512 nx,
                   __m512 ny, __m512 nz, __m512 inc) {
  px -= t.x0;
  py -= t.y0;
  if (in_tile == 0xFFFF) {
    const size_t p0 = static_cast<size_t>(py) * t.width + px;
    const size_t w = t.width;
    _mm_storeu_ps(t.depth + p0, Row<0>(z));
    _mm_storeu_ps(t.depth + p0 + w, Row<1>(z));
    _mm_storeu_ps(t.depth + p0 + 2 * w, Row<2>(z));
    _mm_storeu_ps(t.depth + p0 + 3 * w, Row<3>(z));
    if (t.inst_map) {
      auto rows16 = [&](uint16_t* map, __m256i v) {
        const __m128i lo = _mm256_castsi256_si128(v), hi = _mm256_extracti128_si256(v, 1);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p0), lo);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p0 + w), _mm_unpackhi_epi64(lo, lo));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p0 + 2 * w), hi);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p0 + 3 * w), _mm_unpackhi_epi64(hi, hi));
      };
      rows16(t.inst_map, inst);
      rows16(t.cat_map, cat);
      if (t.part_map) rows16(t.part_map, part);
    }
    if (t.nocs) {
      StoreXyz4(t.nocs + 3 * p0, Row<0>(nocs[0]), Row<0>(nocs[1]), Row<0>(nocs[2]));
      StoreXyz4(t.nocs + 3 * (p0 + w), Row<1>(nocs[0]), Row<1>(nocs[1]), Row<1>(nocs[2]));
      StoreXyz4(t.nocs + 3 * (p0 + 2 * w), Row<2>(nocs[0]), Row<2>(nocs[1]), Row<2>(nocs[2]));
      StoreXyz4(t.nocs + 3 * (p0 + 3 * w), Row<3>(nocs[0]), Row<3>(nocs[1]), Row<3>(nocs[2]));
    }
    if (t.normals) {
      StoreXyz4(t.normals + 3 * p0, Row<0>(nx), Row<0>(ny), Row<0>(nz));
      StoreXyz4(t.normals + 3 * (p0 + w), Row<1>(nx), Row<1>(ny), Row<1>(nz));
      StoreXyz4(t.normals + 3 * (p0 + 2 * w), Row<2>(nx), Row<2>(ny), Row<2>(nz));
      StoreXyz4(t.normals + 3 * (p0 + 3 * w), Row<3>(nx), Row<3>(ny), Row<3>(nz));
      _mm_storeu_ps(t.incidence + p0, Row<0>(inc));
      _mm_storeu_ps(t.incidence + p0 + w, Row<1>(inc));
      _mm_storeu_ps(t.incidence + p0 + 2 * w, Row<2>(inc));
      _mm_storeu_ps(t.incidence + p0 + 3 * w, Row<3>(inc));
    }
    return;
  }
  // Ragged edge: through packet-local arrays (one 64-byte store each, read
  // back lane by lane, which store forwarding serves).
  alignas(64) float za[16], n0[16], n1[16], n2[16], xa[16], ya[16], wa[16], ia[16];
  alignas(64) uint16_t insta[16], cata[16], parta[16];
  _mm512_store_ps(za, z);
  _mm512_store_ps(n0, nocs[0]);
  _mm512_store_ps(n1, nocs[1]);
  _mm512_store_ps(n2, nocs[2]);
  _mm512_store_ps(xa, nx);
  _mm512_store_ps(ya, ny);
  _mm512_store_ps(wa, nz);
  _mm512_store_ps(ia, inc);
  _mm256_store_si256(reinterpret_cast<__m256i*>(insta), inst);
  _mm256_store_si256(reinterpret_cast<__m256i*>(cata), cat);
  _mm256_store_si256(reinterpret_cast<__m256i*>(parta), part);
  for (int i = 0; i < 16; ++i) {
    if (!((in_tile >> i) & 1)) continue;
    const size_t p = static_cast<size_t>(py + i / 4) * t.width + px + i % 4;
    t.depth[p] = za[i];
    if (t.inst_map) {
      t.inst_map[p] = insta[i];
      t.cat_map[p] = cata[i];
      if (t.part_map) t.part_map[p] = parta[i];
    }
    if (t.nocs) {
      t.nocs[3 * p] = n0[i];
      t.nocs[3 * p + 1] = n1[i];
      t.nocs[3 * p + 2] = n2[i];
    }
    if (t.normals) {
      t.normals[3 * p] = xa[i];
      t.normals[3 * p + 1] = ya[i];
      t.normals[3 * p + 2] = wa[i];
      t.incidence[p] = ia[i];
    }
  }
}

// Depth only: z where hit, else 0.
void StoreDepth16(float* depth, int width, int px, int py, __mmask16 in_tile,
                  const RTCRayHit16& rh) {
  const __m512i invalid = _mm512_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  const __mmask16 hit =
      in_tile & _mm512_cmpneq_epi32_mask(_mm512_load_si512(rh.hit.geomID), invalid);
  const __m512 z = _mm512_maskz_mov_ps(hit, _mm512_load_ps(rh.ray.tfar));
  if (in_tile == 0xFFFF) {
    const size_t p0 = static_cast<size_t>(py) * width + px;
    _mm_storeu_ps(depth + p0, Row<0>(z));
    _mm_storeu_ps(depth + p0 + width, Row<1>(z));
    _mm_storeu_ps(depth + p0 + 2 * width, Row<2>(z));
    _mm_storeu_ps(depth + p0 + 3 * width, Row<3>(z));
    return;
  }
  alignas(64) float za[16];
  _mm512_store_ps(za, z);
  for (int i = 0; i < 16; ++i) {
    if ((in_tile >> i) & 1) depth[static_cast<size_t>(py + i / 4) * width + px + i % 4] = za[i];
  }
}

// Shades one traced 16-lane packet and stores it: per instance present in
// the packet (usually one, at silhouettes two or three) one masked pass of
// gathers (face normal, the triangle's 3 vertex indices and 9 coordinates,
// part label) and the arithmetic of the SSE path on 16 lanes. Visible-pixel
// statistics go to `local` (null = not wanted).
void ShadePacket16(const PacketTargets& t, int px, int py, __mmask16 in_tile,
                   const RTCRayHit16& rh, const InstanceInfo* table, VisibleStats* local,
                   const size_t* part_offset) {
  const __m512i invalid = _mm512_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  const __m512i inst_v = _mm512_load_si512(rh.hit.instID[0]);
  const __mmask16 hit =
      in_tile & _mm512_cmpneq_epi32_mask(_mm512_load_si512(rh.hit.geomID), invalid);
  const __m512 z = _mm512_maskz_mov_ps(hit, _mm512_load_ps(rh.ray.tfar));
  const __m512 dx = _mm512_load_ps(rh.ray.dir_x), dy = _mm512_load_ps(rh.ray.dir_y);
  const __m512 zero = _mm512_setzero_ps();
  const __m256i zero16 = _mm256_setzero_si256();
  const bool normals = t.normals != nullptr;
  // A whole packet on one support plane (most of a table scene): one normal.
  if (normals && hit == 0xFFFF) {
    const unsigned first = rh.hit.instID[0][0];
    if (table[first].flat &&
        _mm512_cmpeq_epi32_mask(inst_v, _mm512_set1_epi32(static_cast<int>(first))) == 0xFFFF) {
      const Vec3f& n = table[first].flat_normal;
      __m512 nx = _mm512_set1_ps(n.x()), ny = _mm512_set1_ps(n.y()), nz = _mm512_set1_ps(n.z());
      __m512 inc;
      NormalizeAndIncidence16(dx, dy, &nx, &ny, &nz, &inc);
      const __m512 nocs[3] = {zero, zero, zero};
      StorePacket16(t, px, py, in_tile, z, zero16, zero16, zero16, nocs, nx, ny, nz, inc);
      return;
    }
  }
  __m512 nx = zero, ny = zero, nz = zero;
  __m512 nocs[3] = {zero, zero, zero};
  __m512i inst = _mm512_setzero_si512(), cat = inst, part = inst;
  const __m512i prim = _mm512_load_si512(rh.hit.primID);
  const __m512i prim16 = _mm512_slli_epi32(prim, 4);  // MeshRecord::kRecord floats per face
  __mmask16 remaining = hit;
  while (remaining) {
    const unsigned g = rh.hit.instID[0][__builtin_ctz(remaining)];
    const __mmask16 m =
        remaining & _mm512_cmpeq_epi32_mask(inst_v, _mm512_set1_epi32(static_cast<int>(g)));
    remaining &= static_cast<__mmask16>(~m);
    const InstanceInfo& info = table[g];
    const MeshRecord& mesh = *info.mesh;
    const float* rec = mesh.face_records;
    auto field = [&](int k) {
      return _mm512_mask_i32gather_ps(zero, m, _mm512_add_epi32(prim16, _mm512_set1_epi32(k)),
                                      rec, 4);
    };
    if (normals) {
      const __m512 fx = field(9), fy = field(10), fz = field(11);
      const Mat3f& r = info.normal_from_mesh;
      auto rot = [&](int row) {
        return _mm512_add_ps(
            _mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(r(row, 0)), fx),
                          _mm512_mul_ps(_mm512_set1_ps(r(row, 1)), fy)),
            _mm512_mul_ps(_mm512_set1_ps(r(row, 2)), fz));
      };
      nx = _mm512_mask_mov_ps(nx, m, rot(0));
      ny = _mm512_mask_mov_ps(ny, m, rot(1));
      nz = _mm512_mask_mov_ps(nz, m, rot(2));
    }
    if (info.object_index < 0) continue;  // support geometry: no labels
    inst = _mm512_mask_mov_epi32(inst, m, _mm512_set1_epi32(info.instance_id));
    cat = _mm512_mask_mov_epi32(cat, m, _mm512_set1_epi32(info.category_id));
    if (mesh.num_parts) part = _mm512_mask_mov_epi32(part, m, _mm512_castps_si512(field(12)));
    if (t.nocs) {
      // Barycentric interpolation in mesh units, as the SSE path:
      // ((a + u (b - a)) + v (c - a)) + 0.5.
      const __m512 bu = _mm512_load_ps(rh.hit.u), bv = _mm512_load_ps(rh.hit.v);
      const __m512 half = _mm512_set1_ps(0.5f);
      for (int k = 0; k < 3; ++k) {
        const __m512 a = field(k), ba = field(3 + k), ca = field(6 + k);
        const __m512 v = _mm512_add_ps(
            _mm512_add_ps(_mm512_add_ps(a, _mm512_mul_ps(bu, ba)), _mm512_mul_ps(bv, ca)), half);
        nocs[k] = _mm512_mask_mov_ps(nocs[k], m, v);
      }
    }
    if (local) {
      // Pixel count and bbox from the lane mask: lane i is (px + i % 4, py + i / 4).
      const int k = info.object_index;
      const unsigned bits = m;
      const unsigned cols = (bits | bits >> 4 | bits >> 8 | bits >> 12) & 0xF;
      int row_first = 4, row_last = -1;
      for (int row = 0; row < 4; ++row) {
        if ((bits >> (4 * row)) & 0xF) {
          row_first = std::min(row_first, row);
          row_last = row;
        }
      }
      local->AddBox(k, __builtin_popcount(bits), px + __builtin_ctz(cols), py + row_first,
                    px + 31 - __builtin_clz(cols), py + row_last);
      if (mesh.num_parts) {
        int64_t* counts = &local->parts[part_offset[k]];
        alignas(64) int labels[16];
        _mm512_store_si512(labels, part);
        for (unsigned b = bits; b; b &= b - 1) ++counts[labels[__builtin_ctz(b)] - 1];
      }
    }
  }
  __m512 inc = zero;
  if (normals) NormalizeAndIncidence16(dx, dy, &nx, &ny, &nz, &inc);
  // Lanes that missed: incidence 0 (the SSE path multiplies by hit = 0).
  inc = _mm512_maskz_mov_ps(hit, inc);
  StorePacket16(t, px, py, in_tile, z, _mm512_cvtepi32_epi16(inst), _mm512_cvtepi32_epi16(cat),
                _mm512_cvtepi32_epi16(part), nocs, nx, ny, nz, inc);
}

// Copies n bytes: the whole 64-byte lines of [dst, dst + n) with streaming
// stores (no read-for-ownership of lines that are overwritten anyway, and the
// frame does not evict the BVH from the caches), the partial lines at the
// two ends with masked ordinary stores.
inline void CopyStreaming(char* dst, const char* src, size_t n) {
  const uintptr_t a = reinterpret_cast<uintptr_t>(dst);
  const size_t head = std::min<size_t>(((a + 63) & ~uintptr_t{63}) - a, n);
  if (head) {
    const __mmask64 m = _cvtu64_mask64((head == 64 ? 0 : (uint64_t{1} << head)) - 1);
    _mm512_mask_storeu_epi8(dst, m, _mm512_maskz_loadu_epi8(m, src));
  }
  size_t i = head;
  for (; i + 64 <= n; i += 64) {
    _mm512_stream_si512(reinterpret_cast<__m512i*>(dst + i), _mm512_loadu_si512(src + i));
  }
  if (i < n) {
    const __mmask64 m = _cvtu64_mask64((uint64_t{1} << (n - i)) - 1);
    _mm512_mask_storeu_epi8(dst + i, m, _mm512_maskz_loadu_epi8(m, src + i));
  }
}

// Prefetches the face record of every hit of a traced packet.
inline void PrefetchFaceRecords(const RTCRayHit16& rh, const InstanceInfo* table) {
  for (int i = 0; i < 16; ++i) {
    if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
    const MeshRecord& mesh = *table[rh.hit.instID[0][i]].mesh;
    _mm_prefetch(reinterpret_cast<const char*>(mesh.face_records +
                                               MeshRecord::kRecord * size_t{rh.hit.primID[i]}),
                 _MM_HINT_T0);
  }
}

// The full-frame pass with 16-wide packets, over tiles kBandWidth wide: per
// packet row of a tile, trace its packets (a batch, see TraceTiles16), shade
// them into a staging band (4 rows x tile width in the images' layouts,
// L1/L2-resident), then copy the band's rows to the images with
// CopyStreaming. The frame's ~11 MB then cost no reads for ownership and do
// not push the BVH out of the caches: all outputs 14.1 -> 12.4 CPU ms per
// frame on the benchmark scene (min of 5 alternating runs). Same per-pixel
// values as shading straight into the images.
void RenderTiles16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                   const PacketTargets& frame, const InstanceInfo* table, VisibleStats* local,
                   const size_t* part_offset) {
  const int tw = grid.tw();
  const int packets = tw / 4;
  struct alignas(64) Slot {
    RTCRayHit16 rh;
    int valid[16];
    int px;
    __mmask16 in_tile;
  };
  std::vector<Slot> slots(packets);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (Slot& slot : slots) {
    for (int i = 0; i < 16; ++i) {
      slot.rh.ray.org_x[i] = 0.0f;
      slot.rh.ray.org_y[i] = 0.0f;
      slot.rh.ray.org_z[i] = 0.0f;
      slot.rh.ray.dir_z[i] = 1.0f;
      slot.rh.ray.time[i] = 0.0f;
      slot.rh.ray.mask[i] = 0xFFFFFFFFu;
      slot.rh.ray.id[i] = static_cast<unsigned>(i);
      slot.rh.ray.flags[i] = 0;
    }
  }
  // The staging band: images of tw x 4 pixels.
  const size_t band = static_cast<size_t>(tw) * 4;
  std::vector<float> band_f(band * 8 + 16);
  std::vector<uint16_t> band_u(band * 3 + 32);
  PacketTargets st;
  st.width = tw;
  st.depth = band_f.data();
  st.incidence = frame.incidence ? band_f.data() + band : nullptr;
  st.nocs = frame.nocs ? band_f.data() + 2 * band : nullptr;
  st.normals = frame.normals ? band_f.data() + 5 * band : nullptr;
  st.inst_map = frame.inst_map ? band_u.data() : nullptr;
  st.cat_map = frame.inst_map ? band_u.data() + band : nullptr;
  st.part_map = frame.part_map ? band_u.data() + 2 * band : nullptr;
  alignas(64) int in_tile_flags[16];
  for (int t = begin; t < end; ++t) {
    int tx0, ty0, tx1, ty1;
    grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
    for (int py = ty0; py < ty1; py += 4) {
      const int rows = std::min(ty1 - py, 4);
      int queued = 0;
      for (int px = tx0; px < tx1; px += 4) {
        const int cols = std::min(tx1 - px, 4);
        unsigned in_mask = 0;
        for (int r = 0; r < rows; ++r) in_mask |= ((1u << cols) - 1) << (4 * r);
        Slot& slot = slots[queued++];
        slot.px = px;
        slot.in_tile = static_cast<__mmask16>(in_mask);
        SetupRays16AndInTile(&slot.rh, slot.valid, in_tile_flags, slot.in_tile, slot.in_tile,
                             _mm_setr_ps(gen.Dx(px), gen.Dx(px + 1), gen.Dx(px + 2),
                                         gen.Dx(px + 3)),
                             gen.Dy(py), gen.Dy(py + 1), gen.Dy(py + 2), gen.Dy(py + 3), nullptr);
        rtcIntersect16(slot.valid, scene, &context, &slot.rh);
        // The face records the shading will gather, requested a packet late
        // (the hits of the packet just traced are not yet readable without
        // a stall) so that they arrive while the rest of the row is traced.
        if (queued >= 2) PrefetchFaceRecords(slots[queued - 2].rh, table);
      }
      if (queued >= 1) PrefetchFaceRecords(slots[queued - 1].rh, table);
      st.x0 = tx0;
      st.y0 = py;
      for (int j = 0; j < queued; ++j) {
        ShadePacket16(st, slots[j].px, py, slots[j].in_tile, slots[j].rh, table, local,
                      part_offset);
      }
      const int width = tx1 - tx0;
      for (int r = 0; r < rows; ++r) {
        const size_t p = static_cast<size_t>(py + r) * frame.width + tx0;
        const size_t s = static_cast<size_t>(r) * tw;
        auto copy = [&](auto* dst, const auto* src, int channels) {
          if (!dst) return;
          using T = std::remove_pointer_t<decltype(dst)>;
          CopyStreaming(reinterpret_cast<char*>(dst + p * channels),
                        reinterpret_cast<const char*>(src + s * channels),
                        sizeof(T) * channels * width);
        };
        copy(frame.depth, st.depth, 1);
        copy(frame.incidence, st.incidence, 1);
        copy(frame.nocs, st.nocs, 3);
        copy(frame.normals, st.normals, 3);
        copy(frame.inst_map, st.inst_map, 1);
        copy(frame.cat_map, st.cat_map, 1);
        copy(frame.part_map, st.part_map, 1);
      }
    }
  }
  _mm_sfence();  // streaming stores are weakly ordered: publish them before the task ends
}

#pragma GCC pop_options

template <typename T>
void Ensure(Image<T>* image, int w, int h, int c, bool wanted) {
  if (!wanted) {
    *image = Image<T>();
  } else if (image->width != w || image->height != h || image->channels != c) {
    *image = Image<T>(w, h, c);  // every pixel is written by the pass
  }
}

Mat3f ToFloat(const Mat3d& m) { return m.cast<float>(); }


void CheckPose(const Pose& pose, const char* what, size_t index) {
  if (!pose.IsFinite()) ThrowInputError("render scene: {} {} has a non-finite pose", what, index);
  const double orth = (pose.R.transpose() * pose.R - Mat3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > 1e-4 || pose.R.determinant() < 0.0) {
    ThrowInputError("render scene: {} {} rotation is not a rotation (|RtR - I| = {:.3g})", what,
                    index, orth);
  }
}

}  // namespace

SupportPrimitive SupportPrimitive::Plane(const Pose& camera_from_plane, double size_x,
                                         double size_z) {
  return {SupportKind::kPlane, camera_from_plane, Vec3d(size_x, 1.0, size_z)};
}
SupportPrimitive SupportPrimitive::Box(const Pose& camera_from_box, const Vec3d& size) {
  return {SupportKind::kBox, camera_from_box, size};
}
SupportPrimitive SupportPrimitive::Cylinder(const Pose& camera_from_cylinder, double radius,
                                            double height) {
  return {SupportKind::kCylinder, camera_from_cylinder, Vec3d(2 * radius, height, 2 * radius)};
}
SupportPrimitive SupportPrimitive::Background(double z, double tan_half_fov_x,
                                              double tan_half_fov_y) {
  // The unit quad lies in y = 0; turn it to face the camera (plane z = const).
  Pose camera_from_plane;
  camera_from_plane.R = AxisAngle(Vec3d::UnitX(), -0.5 * 3.14159265358979323846);
  camera_from_plane.t = Vec3d(0, 0, z);
  const double margin = 1.2;
  return Plane(camera_from_plane, 2 * margin * z * tan_half_fov_x, 2 * margin * z * tan_half_fov_y);
}

RenderOptions RenderOptions::DepthOnly() {
  RenderOptions o;
  o.labels = o.nocs = o.normals = o.object_stats = o.amodal_masks = false;
  return o;
}

void RenderOptions::Check() const {
  if (tile_size < 4 || tile_size % 4 != 0 || tile_size > 256) {
    ThrowInputError("render options: tile_size must be a multiple of 4 in [4, 256] (got {})",
                    tile_size);
  }
  if (!(amodal_margin >= 0.0 && amodal_margin <= 8.0)) {
    ThrowInputError("render options: amodal_margin must be in [0, 8] (got {})", amodal_margin);
  }
}

void RaycasterOptions::Check() const {
  if (packet_width != 0 && packet_width != 8 && packet_width != 16) {
    ThrowInputError("raycaster options: packet_width must be 0, 8 or 16 (got {})", packet_width);
  }
}

struct Raycaster::Impl {
  RaycasterOptions options;
  RTCDevice device = nullptr;
  int packet_width = 16;
  bool avx512 = false;  // 16-wide packets set up and shaded in AVX-512 registers
  std::vector<std::unique_ptr<MeshRecord>> meshes;  // user meshes
  MeshRecord quad, box, cylinder;                   // support prototypes
  size_t stored_triangles = 0;

  ~Impl() {
    for (auto& m : meshes) Release(m.get());
    Release(&quad);
    Release(&box);
    Release(&cylinder);
    if (device) rtcReleaseDevice(device);
  }

  static void Release(MeshRecord* m) {
    if (m->scene) rtcReleaseScene(m->scene);
    m->scene = nullptr;
  }

  void Build(const TriangleMesh& mesh, MeshRecord* rec) {
    rec->num_vertices = mesh.NumVertices();
    rec->num_faces = mesh.NumFaces();
    rec->geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rec->vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        rec->geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
        rec->num_vertices));
    auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        rec->geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t),
        rec->num_faces));
    if (!rec->vertices || !idx) ThrowInputError("embree: cannot allocate mesh buffers");
    for (size_t i = 0; i < rec->num_vertices; ++i) {
      for (int k = 0; k < 3; ++k) rec->vertices[3 * i + k] = mesh.vertices[i][k];
    }
    for (size_t f = 0; f < rec->num_faces; ++f) {
      for (int k = 0; k < 3; ++k) idx[3 * f + k] = static_cast<uint32_t>(mesh.faces[f][k]);
    }
    rec->indices = idx;
    rtcSetGeometryBuildQuality(rec->geometry, ToEmbree(options.mesh_build_quality));
    rtcCommitGeometry(rec->geometry);
    rec->scene = rtcNewScene(device);
    if (options.robust) rtcSetSceneFlags(rec->scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(rec->scene, ToEmbree(options.mesh_build_quality));
    rtcAttachGeometryByID(rec->scene, rec->geometry, 0);
    rtcReleaseGeometry(rec->geometry);  // the scene holds the reference
    {
      FlushDenormalsScope ftz;
      rtcCommitScene(rec->scene);
    }
    rec->RecomputeNormalsAndBounds();
  }

  const MeshRecord& Support(SupportKind kind) const {
    switch (kind) {
      case SupportKind::kPlane: return quad;
      case SupportKind::kBox: return box;
      case SupportKind::kCylinder: return cylinder;
    }
    return quad;
  }

  // Validates the scene and lists what each instance geomID means.
  std::vector<InstanceInfo> Instances(const RenderScene& scene) const {
    std::vector<InstanceInfo> infos;
    infos.reserve(scene.objects.size() + scene.supports.size());
    std::vector<uint16_t> ids;
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      const ObjectInstance& o = scene.objects[i];
      if (o.mesh < 0 || o.mesh >= static_cast<int>(meshes.size())) {
        ThrowInputError("render scene: object {} uses mesh {}, but {} meshes are stored", i, o.mesh,
                        meshes.size());
      }
      CheckPose(o.camera_from_object, "object", i);
      if (!(std::isfinite(o.scale) && o.scale > 0.0)) {
        ThrowInputError("render scene: object {} scale must be positive and finite (got {})", i,
                        o.scale);
      }
      if (o.instance_id == 0) ThrowInputError("render scene: object {} has instance_id 0", i);
      ids.push_back(o.instance_id);
      InstanceInfo info;
      info.mesh = meshes[o.mesh].get();
      info.object_index = static_cast<int>(i);
      info.instance_id = o.instance_id;
      info.category_id = o.category_id;
      info.linear = ToFloat(o.camera_from_object.R * o.scale);
      info.normal_from_mesh = ToFloat(o.camera_from_object.R);
      info.translation = o.camera_from_object.t.cast<float>();
      infos.push_back(info);
    }
    std::sort(ids.begin(), ids.end());
    if (std::adjacent_find(ids.begin(), ids.end()) != ids.end()) {
      ThrowInputError("render scene: instance ids must be unique (id {} repeats)",
                      *std::adjacent_find(ids.begin(), ids.end()));
    }
    for (size_t i = 0; i < scene.supports.size(); ++i) {
      const SupportPrimitive& s = scene.supports[i];
      CheckPose(s.camera_from_primitive, "support", i);
      Vec3d size = s.size;
      if (s.kind == SupportKind::kPlane) size.y() = 1.0;
      if (!(size.allFinite() && (size.array() > 0.0).all())) {
        ThrowInputError("render scene: support {} size must be positive and finite", i);
      }
      InstanceInfo info;
      info.mesh = &Support(s.kind);
      info.linear = ToFloat(s.camera_from_primitive.R * size.asDiagonal());
      info.normal_from_mesh = ToFloat(s.camera_from_primitive.R * size.cwiseInverse().asDiagonal());
      if (s.kind == SupportKind::kPlane) {
        info.flat = true;
        info.flat_normal = info.normal_from_mesh * Vec3f(info.mesh->face_normals[0],
                                                         info.mesh->face_normals[1],
                                                         info.mesh->face_normals[2]);
      }
      info.translation = s.camera_from_primitive.t.cast<float>();
      infos.push_back(info);
    }
    return infos;
  }

  // A top-level scene of instances: all of them, or only `only` (>= 0).
  SceneHandle MakeScene(const std::vector<InstanceInfo>& infos, int only = -1) const {
    SceneHandle handle(rtcNewScene(device));
    rtcSetSceneBuildQuality(handle.scene, RTC_BUILD_QUALITY_MEDIUM);
    for (size_t i = 0; i < infos.size(); ++i) {
      if (only >= 0 && static_cast<int>(i) != only) continue;
      const InstanceInfo& info = infos[i];
      RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(g, info.mesh->scene);
      float xfm[12];  // column-major 3x4
      for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) xfm[3 * c + r] = info.linear(r, c);
      }
      for (int r = 0; r < 3; ++r) xfm[9 + r] = info.translation[r];
      rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
      rtcCommitGeometry(g);
      rtcAttachGeometryByID(handle.scene, g, static_cast<unsigned>(i));
      rtcReleaseGeometry(g);
    }
    FlushDenormalsScope ftz;
    rtcCommitScene(handle.scene);
    return handle;
  }

  template <int N>
  void RenderN(const RenderScene& scene, const Camera& camera, const RenderOptions& options,
               Frame* frame) const;
  template <int N>
  int64_t TraceBareN(const RenderScene& scene, const Camera& camera,
                     const RenderOptions& options) const;
  template <int N>
  void AmodalPass(const std::vector<InstanceInfo>& infos, const Camera& camera,
                  const RenderOptions& options, Frame* frame) const;
};

template <int N>
void Raycaster::Impl::RenderN(const RenderScene& scene, const Camera& camera,
                              const RenderOptions& options, Frame* frame) const {
  using RayHit = typename Packet<N>::RayHit;
  constexpr int kW = Packet<N>::kW;
  const std::vector<InstanceInfo> infos = Instances(scene);
  const SceneHandle top = MakeScene(infos);
  const int w = camera.width, h = camera.height;
  const bool stats = options.object_stats;
  const bool labels = options.labels || stats;
  const size_t num_objects = scene.objects.size();
  std::vector<size_t> part_offset(num_objects + 1, 0);
  for (size_t k = 0; k < num_objects; ++k) {
    part_offset[k + 1] = part_offset[k] + infos[k].mesh->num_parts;
  }
  const bool any_parts = part_offset[num_objects] > 0;

  Ensure(&frame->depth, w, h, 1, true);
  Ensure(&frame->instance_ids, w, h, 1, labels);
  Ensure(&frame->category_ids, w, h, 1, labels);
  Ensure(&frame->part_ids, w, h, 1, labels && any_parts);
  Ensure(&frame->nocs, w, h, 3, options.nocs);
  Ensure(&frame->normals, w, h, 3, options.normals);
  Ensure(&frame->incidence, w, h, 1, options.normals);
  frame->objects.clear();

  const RayGen gen(camera, 0, w, 0, h);
  // The AVX-512 full pass works in tiles kBandWidth wide (RenderTiles16).
  const bool staged = N == 16 && avx512 && (labels || options.nocs || options.normals);
  const TileGrid grid{0, 0, w, h, options.tile_size, staged ? kBandWidth : 0};
  float* depth = frame->depth.data.data();
  uint16_t* inst_map = labels ? frame->instance_ids.data.data() : nullptr;
  uint16_t* cat_map = labels ? frame->category_ids.data.data() : nullptr;
  uint16_t* part_map = frame->part_ids.empty() ? nullptr : frame->part_ids.data.data();
  float* nocs = options.nocs ? frame->nocs.data.data() : nullptr;
  float* normals = options.normals ? frame->normals.data.data() : nullptr;
  float* incidence = options.normals ? frame->incidence.data.data() : nullptr;
  const bool depth_only = !labels && !nocs && !normals;
  const InstanceInfo* info_table = infos.data();
  PacketTargets targets;
  targets.width = w;
  targets.depth = depth;
  targets.inst_map = inst_map;
  targets.cat_map = cat_map;
  targets.part_map = part_map;
  targets.nocs = nocs;
  targets.normals = normals;
  targets.incidence = incidence;
  const AllPixels all;

  VisibleStats visible(stats ? num_objects : 0, part_offset[num_objects]);
  std::mutex merge;
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.count()), [&](const tbb::blocked_range<int>& r) {
    FlushDenormalsScope ftz;
    VisibleStats local(stats ? num_objects : 0, part_offset[num_objects]);
    if (depth_only) {
      TraceTiles<N>(top.scene, gen, grid, r.begin(), r.end(), avx512, all,
                    [&](int px, int py, const int* in_tile, const int*, const RayHit& rh) {
                      if constexpr (N == 16) {
                        if (avx512) {
                          StoreDepth16(depth, w, px, py, InTileMask16(in_tile), rh);
                          return;
                        }
                      }
                      for (int i = 0; i < N; ++i) {
                        if (!in_tile[i]) continue;
                        const bool hit = rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
                        depth[static_cast<size_t>(py + i / kW) * w + px + i % kW] =
                            hit ? rh.ray.tfar[i] : 0.0f;
                      }
                    });
    } else if (staged) {
      RenderTiles16(top.scene, gen, grid, r.begin(), r.end(), targets, info_table,
                    stats ? &local : nullptr, part_offset.data());
    } else {
      TraceTiles<N>(top.scene, gen, grid, r.begin(), r.end(), avx512, all, [&](int px, int py,
                                                                                const int* in_tile,
                                                                                const int*,
                                                                                const RayHit& rh) {
        // Fast path: a whole packet on one support plane (most of a table
        // scene) needs only depth and one normal.
        if (normals) {
          const unsigned first = rh.hit.instID[0][0];
          bool flat = first != RTC_INVALID_GEOMETRY_ID && info_table[first].flat;
          for (int i = 0; i < N && flat; ++i) {
            flat = in_tile[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID &&
                   rh.hit.instID[0][i] == first;
          }
          if (flat) {
            const Vec3f& n = info_table[first].flat_normal;
            alignas(64) float fx[N], fy[N], fz[N], one[N], inc[N];
            for (int i = 0; i < N; ++i) {
              fx[i] = n.x();
              fy[i] = n.y();
              fz[i] = n.z();
              one[i] = 1.0f;
            }
            NormalizeAndIncidence<N>(rh.ray.dir_x, rh.ray.dir_y, one, fx, fy, fz, inc);
            static_assert(kW == 4, "rows of 4 lanes");
            const __m128 zero = _mm_setzero_ps();
            for (int row = 0; row < N / kW; ++row) {
              const size_t p = static_cast<size_t>(py + row) * w + px;
              const int i = row * kW;
              _mm_storeu_ps(depth + p, _mm_load_ps(rh.ray.tfar + i));
              if (inst_map) {
                std::memset(inst_map + p, 0, kW * sizeof(uint16_t));
                std::memset(cat_map + p, 0, kW * sizeof(uint16_t));
                if (part_map) std::memset(part_map + p, 0, kW * sizeof(uint16_t));
              }
              if (nocs) StoreXyz4(nocs + 3 * p, zero, zero, zero);
              StoreXyz4(normals + 3 * p, _mm_load_ps(fx + i), _mm_load_ps(fy + i),
                        _mm_load_ps(fz + i));
              _mm_storeu_ps(incidence + p, _mm_load_ps(inc + i));
            }
            return;
          }
        }
        // Two stages so that no output store can alias an input the compiler
        // would then have to reload: gather into packet-local arrays, then
        // scatter the packet's rows into the images.
        alignas(64) float z[N], nx[N], ny[N], nz[N], hitf[N], nocs_v[3][N];
        alignas(64) uint16_t inst[N], cat[N], part[N];
        // Most packets lie wholly on one object: then the instance, mesh and
        // statistics are looked up once per packet, not per lane.
        const unsigned g0 = rh.hit.instID[0][0];
        bool uniform = g0 != RTC_INVALID_GEOMETRY_ID && info_table[g0].object_index >= 0;
        for (int i = 0; i < N && uniform; ++i) {
          uniform = in_tile[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID &&
                    rh.hit.instID[0][i] == g0;
        }
        if (uniform) {
          const InstanceInfo& info = info_table[g0];
          const MeshRecord& mesh = *info.mesh;
          const uint16_t* face_parts = mesh.num_parts ? mesh.parts.data() : nullptr;
          const float* face_normals = mesh.face_normals.data();
          const float* vertices = mesh.vertices;
          const uint32_t* indices = mesh.indices;
          const Mat3f& m = info.normal_from_mesh;
          for (int i = 0; i < N; ++i) {
            z[i] = rh.ray.tfar[i];
            inst[i] = info.instance_id;
            cat[i] = info.category_id;
            const unsigned prim = rh.hit.primID[i];
            part[i] = face_parts ? static_cast<uint16_t>(face_parts[prim] + 1) : 0;
            if (nocs) {
              // Barycentric interpolation in mesh units: exact on the triangle.
              const float bu = rh.hit.u[i], bv = rh.hit.v[i];
              const float* a = vertices + 3 * indices[3 * prim];
              const float* b = vertices + 3 * indices[3 * prim + 1];
              const float* c = vertices + 3 * indices[3 * prim + 2];
              for (int k = 0; k < 3; ++k) {
                nocs_v[k][i] = a[k] + bu * (b[k] - a[k]) + bv * (c[k] - a[k]) + 0.5f;
              }
            } else {
              nocs_v[0][i] = nocs_v[1][i] = nocs_v[2][i] = 0.0f;
            }
            if (normals) {
              const float* f = face_normals + 3 * prim;
              nx[i] = m(0, 0) * f[0] + m(0, 1) * f[1] + m(0, 2) * f[2];
              ny[i] = m(1, 0) * f[0] + m(1, 1) * f[1] + m(1, 2) * f[2];
              nz[i] = m(2, 0) * f[0] + m(2, 1) * f[1] + m(2, 2) * f[2];
            } else {
              nx[i] = ny[i] = nz[i] = 0.0f;
            }
            hitf[i] = normals ? 1.0f : 0.0f;
          }
          if (stats) {
            const int k = info.object_index;
            local.AddBox(k, N, px, py, px + kW - 1, py + N / kW - 1);
            if (face_parts) {
              int64_t* counts = &local.parts[part_offset[k]];
              for (int i = 0; i < N; ++i) ++counts[part[i] - 1];
            }
          }
        } else {
          for (int i = 0; i < N; ++i) {
            z[i] = nx[i] = ny[i] = nz[i] = hitf[i] = 0.0f;
            nocs_v[0][i] = nocs_v[1][i] = nocs_v[2][i] = 0.0f;
            inst[i] = cat[i] = part[i] = 0;
            if (!in_tile[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
            z[i] = rh.ray.tfar[i];
            const InstanceInfo& info = info_table[rh.hit.instID[0][i]];
            const MeshRecord& mesh = *info.mesh;
            const unsigned prim = rh.hit.primID[i];
            if (info.object_index >= 0) {
              inst[i] = info.instance_id;
              cat[i] = info.category_id;
              if (mesh.num_parts) part[i] = static_cast<uint16_t>(mesh.parts[prim] + 1);
              if (stats) {
                local.Add(info.object_index, px + i % kW, py + i / kW);
                if (part[i]) ++local.parts[part_offset[info.object_index] + part[i] - 1];
              }
              if (nocs) {
                // Barycentric interpolation in mesh units: exact on the triangle.
                const float bu = rh.hit.u[i], bv = rh.hit.v[i];
                const float* a = mesh.vertices + 3 * mesh.indices[3 * prim];
                const float* b = mesh.vertices + 3 * mesh.indices[3 * prim + 1];
                const float* c = mesh.vertices + 3 * mesh.indices[3 * prim + 2];
                for (int k = 0; k < 3; ++k) {
                  nocs_v[k][i] = a[k] + bu * (b[k] - a[k]) + bv * (c[k] - a[k]) + 0.5f;
                }
              }
            }
            if (normals) {
              const float* f = &mesh.face_normals[3 * prim];
              const Mat3f& m = info.normal_from_mesh;
              nx[i] = m(0, 0) * f[0] + m(0, 1) * f[1] + m(0, 2) * f[2];
              ny[i] = m(1, 0) * f[0] + m(1, 1) * f[1] + m(1, 2) * f[2];
              nz[i] = m(2, 0) * f[0] + m(2, 1) * f[1] + m(2, 2) * f[2];
              hitf[i] = 1.0f;
            }
          }
        }
        alignas(64) float inc[N];
        if (normals) NormalizeAndIncidence<N>(rh.ray.dir_x, rh.ray.dir_y, hitf, nx, ny, nz, inc);
        // Whole rows of 4 in-tile lanes (every row but at a ragged image
        // edge) are stored with vector stores.
        for (int row = 0; row < N / kW; ++row) {
          const int i = row * kW;
          if (!(in_tile[i] && in_tile[i + kW - 1])) continue;
          const size_t p = static_cast<size_t>(py + row) * w + px;
          _mm_storeu_ps(depth + p, _mm_load_ps(z + i));
          if (inst_map) {
            std::memcpy(inst_map + p, inst + i, kW * sizeof(uint16_t));
            std::memcpy(cat_map + p, cat + i, kW * sizeof(uint16_t));
            if (part_map) std::memcpy(part_map + p, part + i, kW * sizeof(uint16_t));
          }
          if (nocs) {
            StoreXyz4(nocs + 3 * p, _mm_load_ps(nocs_v[0] + i), _mm_load_ps(nocs_v[1] + i),
                      _mm_load_ps(nocs_v[2] + i));
          }
          if (normals) {
            StoreXyz4(normals + 3 * p, _mm_load_ps(nx + i), _mm_load_ps(ny + i),
                      _mm_load_ps(nz + i));
            _mm_storeu_ps(incidence + p, _mm_load_ps(inc + i));
          }
        }
        for (int i = 0; i < N; ++i) {
          if (!in_tile[i] || (in_tile[i - i % kW] && in_tile[i - i % kW + kW - 1])) continue;
          const size_t p = static_cast<size_t>(py + i / kW) * w + px + i % kW;
          depth[p] = z[i];
          if (inst_map) {
            inst_map[p] = inst[i];
            cat_map[p] = cat[i];
            if (part_map) part_map[p] = part[i];
          }
          if (nocs) {
            nocs[3 * p] = nocs_v[0][i];
            nocs[3 * p + 1] = nocs_v[1][i];
            nocs[3 * p + 2] = nocs_v[2][i];
          }
          if (normals) {
            normals[3 * p] = nx[i];
            normals[3 * p + 1] = ny[i];
            normals[3 * p + 2] = nz[i];
            incidence[p] = inc[i];
          }
        }
      });
    }
    if (stats) {
      std::lock_guard<std::mutex> lock(merge);
      visible.Merge(local);
    }
  });

  if (stats) {
    frame->objects.resize(num_objects);
    for (size_t k = 0; k < num_objects; ++k) {
      ObjectStats& s = frame->objects[k];
      s.instance_id = scene.objects[k].instance_id;
      s.px_count_visib = visible.count[k];
      if (s.px_count_visib > 0) {
        s.bbox_visib = {visible.x0[k], visible.y0[k], visible.x1[k] - visible.x0[k] + 1,
                        visible.y1[k] - visible.y0[k] + 1};
      }
      s.part_px_visib.assign(visible.parts.begin() + part_offset[k],
                             visible.parts.begin() + part_offset[k + 1]);
      s.part_px_all.assign(part_offset[k + 1] - part_offset[k], 0);
    }
    AmodalPass<N>(infos, camera, options, frame);
  }
  if (!options.labels) {  // computed only for the statistics
    frame->instance_ids = {};
    frame->category_ids = {};
    frame->part_ids = {};
  }
}

// Each object rendered alone over its projected bbox, in enlarged-image
// coordinates (BOP counts the truncated part too). Inside the image the full
// frame already answers most pixels: where the object is visible it is hit,
// and where the full-frame ray missed everything it cannot be hit. Only the
// remaining pixels (behind other geometry, or outside the image) are traced,
// against a single-instance scene (the mesh BVH is shared).
template <int N>
void Raycaster::Impl::AmodalPass(const std::vector<InstanceInfo>& infos, const Camera& camera,
                                 const RenderOptions& options, Frame* frame) const {
  using RayHit = typename Packet<N>::RayHit;
  constexpr int kW = Packet<N>::kW;
  const int w = camera.width, h = camera.height;
  const int lim_x0 = -static_cast<int>(std::ceil(options.amodal_margin * w));
  const int lim_y0 = -static_cast<int>(std::ceil(options.amodal_margin * h));
  const int lim_x1 = w - lim_x0, lim_y1 = h - lim_y0;
  const RayGen gen(camera, lim_x0, lim_x1, lim_y0, lim_y1);
  const float* depth = frame->depth.data.data();
  const uint16_t* inst_map = frame->instance_ids.data.data();
  const uint16_t* part_map = frame->part_ids.empty() ? nullptr : frame->part_ids.data.data();
  for (size_t k = 0; k < frame->objects.size(); ++k) {
    const InstanceInfo& info = infos[k];
    ObjectStats& stats = frame->objects[k];
    // Screen bbox of the 8 corners of the mesh bbox; a corner at or behind
    // the camera plane makes the projection unbounded: use the whole limit.
    int bx0 = lim_x0, by0 = lim_y0, bx1 = lim_x1, by1 = lim_y1;
    bool bounded = true;
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300, zmax = -1e300;
    std::vector<Vec2d> corners;
    for (int c = 0; c < 8; ++c) {
      const Vec3f corner((c & 1) ? info.mesh->hi.x() : info.mesh->lo.x(),
                         (c & 2) ? info.mesh->hi.y() : info.mesh->lo.y(),
                         (c & 4) ? info.mesh->hi.z() : info.mesh->lo.z());
      const Vec3d p = (info.linear * corner + info.translation).cast<double>();
      if (!(p.z() > 1e-6)) {
        bounded = false;
        break;
      }
      const double u = camera.fx * p.x() / p.z() + camera.cx;
      const double v = camera.fy * p.y() / p.z() + camera.cy;
      zmax = std::max(zmax, p.z());
      umin = std::min(umin, u);
      umax = std::max(umax, u);
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
      corners.emplace_back(u, v);
    }
    // The object lies inside its bbox, so every pixel it covers lies inside
    // the convex hull of the 8 projected corners: pixels of the screen box
    // outside the hull are known misses and are not traced.
    const HullTest hull(bounded ? ConvexHull(corners) : std::vector<Vec2d>());
    // Every point of the object has depth <= zmax, so a ray starting beyond
    // it cannot hit (a wide margin covers the float rounding of the instance
    // transform and of Embree's hit distance; closer rays are traced).
    const float z_beyond = bounded ? static_cast<float>(zmax * (1.0 + 1e-3) + 1e-4)
                                   : std::numeric_limits<float>::infinity();
    if (bounded) {
      // Pixel centres inside [umin, umax], plus one pixel for float rounding.
      auto clamp = [](double x, int lo, int hi) {
        return static_cast<int>(std::max<double>(lo, std::min<double>(hi, x)));
      };
      bx0 = clamp(std::floor(umin) - 1, lim_x0, lim_x1);
      bx1 = clamp(std::ceil(umax) + 2, lim_x0, lim_x1);
      by0 = clamp(std::floor(vmin) - 1, lim_y0, lim_y1);
      by1 = clamp(std::ceil(vmax) + 2, lim_y0, lim_y1);
    }
    if (bx1 <= bx0 || by1 <= by0) continue;
    stats.amodal_box = {bx0, by0, bx1 - bx0, by1 - by0};
    const int bw = bx1 - bx0, bh = by1 - by0;
    const uint16_t id = info.instance_id;
    const MeshRecord& mesh = *info.mesh;
    // 0 = miss, else part label + 1 (1 without parts); integer counts after.
    std::vector<uint16_t> hits(static_cast<size_t>(bw) * bh, 0);
    const SceneHandle alone = MakeScene(infos, static_cast<int>(k));
    const TileGrid grid{bx0, by0, bx1, by1, options.tile_size};
    auto in_image = [w, h](int u, int v) { return u >= 0 && v >= 0 && u < w && v < h; };
    // hull.Inside per box row as a span, [span_lo, span_hi].
    std::vector<int> span_lo(bh), span_hi(bh);
    for (int j = 0; j < bh; ++j) hull.RowSpan(by0 + j, bx0, bx1, &span_lo[j], &span_hi[j]);
    auto in_hull = [&](int u, int v) { return u >= span_lo[v - by0] && u <= span_hi[v - by0]; };
    // Where the full frame saw other geometry at depth z, the object cannot
    // be hit before z (the frame would have seen it), so the ray starts just
    // short of z: BVH nodes in front, i.e. most of an object standing on the
    // table, are culled at once. Negative = known answer, not traced.
    auto want = [&](int u, int v) -> float {
      // The known answers first: they are cheaper than the hull test.
      if (!in_image(u, v)) return in_hull(u, v) ? 0.0f : -1.0f;
      const size_t p = static_cast<size_t>(v) * w + u;
      if (!(depth[p] > 0.0f) || inst_map[p] == id) return -1.0f;
      const float tnear = depth[p] * (1.0f - 1e-5f);
      if (tnear > z_beyond) return -1.0f;  // the frame saw something behind the object
      return in_hull(u, v) ? tnear : -1.0f;
    };
    AmodalWant16 want16;
    want16.w = w;
    want16.h = h;
    want16.depth = depth;
    want16.inst_map = inst_map;
    want16.id = id;
    want16.z_beyond = z_beyond;
    want16.by0 = by0;
    want16.span_lo = span_lo.data();
    want16.span_hi = span_hi.data();
    want16.gen = &gen;
    want16.bounded = bounded;
    if (bounded) {
      // The ray in mesh units: p_mesh = L^-1 (p_cam - t), L = R * scale.
      const Mat3d inv = info.linear.cast<double>().inverse();
      const Vec3d o = -(inv * info.translation.cast<double>());
      const Vec3d lo = info.mesh->lo.cast<double>(), hi = info.mesh->hi.cast<double>();
      const double margin = 1e-3 * (hi - lo).norm() + 1e-6;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) want16.m[a][b] = static_cast<float>(inv(a, b));
        want16.o[a] = static_cast<float>(o[a]);
        want16.lo[a] = static_cast<float>(lo[a] - margin);
        want16.hi[a] = static_cast<float>(hi[a] + margin);
      }
    }
    tbb::parallel_for(tbb::blocked_range<int>(0, grid.count()), [&](const tbb::blocked_range<int>& r) {
      FlushDenormalsScope ftz;
      auto on_packet = [&](int px, int py, const int* in_tile, const int* valid, const RayHit& rh) {
                      for (int i = 0; i < N; ++i) {
                        if (!valid[i]) continue;  // known answer, filled in below
                        const int u = px + i % kW, v = py + i / kW;
                        uint16_t label = 0;
                        if (rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
                          label = mesh.num_parts ? mesh.parts[rh.hit.primID[i]] + 1 : 1;
                        }
                        hits[static_cast<size_t>(v - by0) * bw + (u - bx0)] = label;
                      }
      };
      if constexpr (N == 16) {
        if (avx512) {
          TraceAmodal16(alone.scene, gen, grid, r.begin(), r.end(), want16,
                        [&](int u, int v, const RTCRayHit16& rh, int i) {
                          uint16_t label = 0;
                          if (rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
                            label = mesh.num_parts ? mesh.parts[rh.hit.primID[i]] + 1 : 1;
                          }
                          hits[static_cast<size_t>(v - by0) * bw + (u - bx0)] = label;
                        });
          return;
        }
      }
      TraceTiles<N>(alone.scene, gen, grid, r.begin(), r.end(), false, want, on_packet);
    });
    // The known hits: where the full frame sees the object (inside its
    // visible bbox); every other known pixel is a miss, as `hits` starts.
    if (!stats.bbox_visib.empty()) {
      const int vx0 = std::max(stats.bbox_visib.x, bx0);
      const int vx1 = std::min(stats.bbox_visib.x + stats.bbox_visib.w, bx1);
      const int vy0 = std::max(stats.bbox_visib.y, by0);
      const int vy1 = std::min(stats.bbox_visib.y + stats.bbox_visib.h, by1);
      for (int v = vy0; v < vy1; ++v) {
        const uint16_t* inst_row = inst_map + static_cast<size_t>(v) * w;
        const uint16_t* part_row = part_map ? part_map + static_cast<size_t>(v) * w : nullptr;
        uint16_t* hit_row = hits.data() + static_cast<size_t>(v - by0) * bw - bx0;
        if (avx512) {
          FillKnownHits16(inst_row, mesh.num_parts ? part_row : nullptr, hit_row, vx0, vx1, id);
          continue;
        }
        for (int u = vx0; u < vx1; ++u) {
          if (inst_row[u] == id) hit_row[u] = mesh.num_parts ? part_row[u] : 1;
        }
      }
    }
    // Counts over the box: local accumulators, one row at a time.
    int x0 = bw, y0 = bh, x1 = -1, y1 = -1;
    int64_t count = 0;
    std::vector<int64_t> part_count(mesh.num_parts, 0);
    if (options.amodal_masks) stats.amodal_mask = MaskImage(bw, bh, 1, 0);
    uint8_t* mask = options.amodal_masks ? stats.amodal_mask.data.data() : nullptr;
    for (int j = 0; j < bh; ++j) {
      const uint16_t* row = hits.data() + static_cast<size_t>(j) * bw;
      if (avx512) {
        int row_count, first, last;
        // Labels by compares for a few parts (the categories have 1-4), else one by one.
        const bool few_parts = mesh.num_parts <= 16;
        CountHitRow16(row, bw, mask ? mask + static_cast<size_t>(j) * bw : nullptr,
                      few_parts ? mesh.num_parts : 0, part_count.data(), &row_count, &first,
                      &last);
        if (row_count == 0) continue;
        if (!few_parts) {
          for (int i = first; i <= last; ++i) {
            if (row[i]) ++part_count[row[i] - 1];
          }
        }
        count += row_count;
        x0 = std::min(x0, first);
        x1 = std::max(x1, last);
        y0 = std::min(y0, j);
        y1 = j;
        continue;
      }
      int row_count = 0, first = bw, last = -1;
      for (int i = 0; i < bw; ++i) {
        const bool hit = row[i] != 0;
        row_count += hit;
        if (hit) {
          first = std::min(first, i);
          last = i;
        }
      }
      if (row_count == 0) continue;
      count += row_count;
      x0 = std::min(x0, first);
      x1 = std::max(x1, last);
      y0 = std::min(y0, j);
      y1 = j;
      if (mask) {
        uint8_t* mask_row = mask + static_cast<size_t>(j) * bw;
        for (int i = first; i <= last; ++i) mask_row[i] = row[i] != 0;
      }
      if (mesh.num_parts) {
        for (int i = first; i <= last; ++i) {
          if (row[i]) ++part_count[row[i] - 1];
        }
      }
    }
    stats.px_count_all = count;
    stats.part_px_all = part_count;
    x0 += bx0;
    x1 += bx0;
    y0 += by0;
    y1 += by0;
    if (stats.px_count_all > 0) {
      stats.bbox_obj = {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
      stats.visib_fract =
          static_cast<double>(stats.px_count_visib) / static_cast<double>(stats.px_count_all);
    }
  }
}

template <int N>
int64_t Raycaster::Impl::TraceBareN(const RenderScene& scene, const Camera& camera,
                                    const RenderOptions& options) const {
  using RayHit = typename Packet<N>::RayHit;
  const std::vector<InstanceInfo> infos = Instances(scene);
  const SceneHandle top = MakeScene(infos);
  const RayGen gen(camera, 0, camera.width, 0, camera.height);
  const TileGrid grid{0, 0, camera.width, camera.height, options.tile_size};
  std::atomic<int64_t> total{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.count()), [&](const tbb::blocked_range<int>& r) {
    FlushDenormalsScope ftz;
    int64_t hits = 0;
    TraceTiles<N>(top.scene, gen, grid, r.begin(), r.end(), avx512, AllPixels(),
                  [&hits](int, int, const int* in_tile, const int*, const RayHit& rh) {
                    for (int i = 0; i < N; ++i) {
                      hits += in_tile[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
                    }
                  });
    total += hits;
  });
  return total.load();
}

Raycaster::Raycaster(const RaycasterOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Check();
  impl_->options = options;
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) ThrowInputError("embree: rtcNewDevice failed (error {})", rtcGetDeviceError(nullptr));
  rtcSetDeviceErrorFunction(impl_->device, EmbreeError, nullptr);
  const bool native16 = rtcGetDeviceProperty(impl_->device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED);
  const bool avx512 = __builtin_cpu_supports("avx512f");
  impl_->packet_width = options.packet_width ? options.packet_width : (native16 && avx512 ? 16 : 8);
  impl_->avx512 = options.avx512 && impl_->packet_width == 16 && avx512 &&
                  __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
                  __builtin_cpu_supports("avx512vl");
  impl_->Build(MakeUnitQuadXZ(), &impl_->quad);
  impl_->Build(MakeUnitBox(), &impl_->box);
  impl_->Build(MakeUnitCylinder(64), &impl_->cylinder);
}

Raycaster::~Raycaster() = default;

MeshId Raycaster::AddMesh(const TriangleMesh& mesh, const std::vector<uint16_t>& face_parts) {
  const std::string what = fmt::format("mesh {}", impl_->meshes.size());
  mesh.Validate(what);
  if (!face_parts.empty() && face_parts.size() != mesh.NumFaces()) {
    ThrowInputError("{}: face_parts has {} labels for {} faces", what, face_parts.size(),
                    mesh.NumFaces());
  }
  // 16 * face index must fit the signed 32-bit lanes of the AVX-512 gathers.
  if (mesh.NumFaces() >= (size_t{1} << 27)) {
    ThrowInputError("{}: too many faces (2^27 or more)", what);
  }
  auto rec = std::make_unique<MeshRecord>();
  rec->parts = face_parts;
  for (uint16_t p : face_parts) {
    if (p == 65535) ThrowInputError("{}: part label 65535 is reserved", what);
    rec->num_parts = std::max<int>(rec->num_parts, p + 1);
  }
  for (uint16_t p : face_parts) rec->part_plus1.push_back(static_cast<int32_t>(p) + 1);
  impl_->Build(mesh, rec.get());
  impl_->stored_triangles += rec->num_faces;
  impl_->meshes.push_back(std::move(rec));
  return static_cast<MeshId>(impl_->meshes.size() - 1);
}

void Raycaster::UpdateMeshVertices(MeshId id, const std::vector<Vec3f>& vertices) {
  if (id < 0 || id >= static_cast<int>(impl_->meshes.size())) {
    ThrowInputError("UpdateMeshVertices: unknown mesh {}", id);
  }
  MeshRecord& rec = *impl_->meshes[id];
  if (vertices.size() != rec.num_vertices) {
    ThrowInputError("UpdateMeshVertices: mesh {} has {} vertices, got {}", id, rec.num_vertices,
                    vertices.size());
  }
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite()) ThrowInputError("UpdateMeshVertices: vertex {} is not finite", i);
  }
  for (size_t i = 0; i < vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) rec.vertices[3 * i + k] = vertices[i][k];
  }
  rtcUpdateGeometryBuffer(rec.geometry, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(rec.geometry);
  {
    FlushDenormalsScope ftz;
    rtcCommitScene(rec.scene);
  }
  rec.RecomputeNormalsAndBounds();
}

Frame Raycaster::Render(const RenderScene& scene, const Camera& camera,
                        const RenderOptions& options) const {
  Frame frame;
  RenderInto(scene, camera, options, &frame);
  return frame;
}

void Raycaster::RenderInto(const RenderScene& scene, const Camera& camera,
                           const RenderOptions& options, Frame* frame) const {
  RBPSIM_CHECK(frame != nullptr);
  camera.Check();
  options.Check();
  if (impl_->packet_width == 16) {
    impl_->RenderN<16>(scene, camera, options, frame);
  } else {
    impl_->RenderN<8>(scene, camera, options, frame);
  }
}

int64_t Raycaster::TraceBare(const RenderScene& scene, const Camera& camera,
                             const RenderOptions& options) const {
  camera.Check();
  options.Check();
  return impl_->packet_width == 16 ? impl_->TraceBareN<16>(scene, camera, options)
                                   : impl_->TraceBareN<8>(scene, camera, options);
}

size_t Raycaster::NumMeshes() const { return impl_->meshes.size(); }
size_t Raycaster::NumStoredTriangles() const { return impl_->stored_triangles; }
size_t Raycaster::NumTriangles(MeshId mesh) const {
  RBPSIM_CHECK(mesh >= 0 && mesh < static_cast<int>(impl_->meshes.size()));
  return impl_->meshes[mesh]->num_faces;
}
void Raycaster::MeshBounds(MeshId mesh, Vec3f* lo, Vec3f* hi) const {
  RBPSIM_CHECK(mesh >= 0 && mesh < static_cast<int>(impl_->meshes.size()));
  *lo = impl_->meshes[mesh]->lo;
  *hi = impl_->meshes[mesh]->hi;
}

std::vector<Vec3f> Raycaster::MeshVertices(MeshId mesh) const {
  RBPSIM_CHECK(mesh >= 0 && mesh < static_cast<int>(impl_->meshes.size()));
  const MeshRecord& rec = *impl_->meshes[mesh];
  std::vector<Vec3f> out(rec.num_vertices);
  for (size_t i = 0; i < rec.num_vertices; ++i) {
    out[i] = Vec3f(rec.vertices[3 * i], rec.vertices[3 * i + 1], rec.vertices[3 * i + 2]);
  }
  return out;
}

int Raycaster::PacketWidth() const { return impl_->packet_width; }

std::string Raycaster::Description() const {
  return fmt::format("embree {}.{}.{}, packets {} ({}), mesh build {}{}", RTC_VERSION_MAJOR,
                     RTC_VERSION_MINOR, RTC_VERSION_PATCH, impl_->packet_width,
                     __builtin_cpu_supports("avx512f") ? "avx512" : "no avx512",
                     Name(impl_->options.mesh_build_quality),
                     impl_->options.robust ? ", robust" : "");
}

}  // namespace rbpsim::renderer
