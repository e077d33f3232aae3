#pragma once
// Internal to the vector kernel files (avx512_*.cc and avx2_*.cc): the
// ISA-independent parts they share -- the fixed ray fields, the full pass's
// staging band and the amodal pass's dense packing. Everything is in an
// anonymous namespace on purpose: each kernel file then compiles its own
// copy for its ISA, and the linker can never hand one file's AVX-512 copy of
// an inline function to the AVX2 file or to the baseline files (the ODR
// hazard of sharing inline code between files built for different ISAs).
// Include it from the kernel files only.

#include <embree3/rtcore.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <type_traits>

#include "renderer/packet_tracing.h"
#include "renderer/portable_shading.h"
#include "renderer/raycaster_impl.h"

namespace rbpsim::renderer {
namespace {  // NOLINT(build/namespaces): one copy per kernel file, see above

// The ray fields that no camera packet changes: origin 0, dir_z 1, time 0,
// mask, id = lane, flags 0. Embree writes only tfar and the hit, so a packet
// buffer needs this once, not per trace.
template <int N, typename RayHitN>
void InitFixedRayFields(RayHitN* rh, unsigned ray_mask) {
  for (int i = 0; i < N; ++i) {
    rh->ray.org_x[i] = 0.0f;
    rh->ray.org_y[i] = 0.0f;
    rh->ray.org_z[i] = 0.0f;
    rh->ray.dir_z[i] = 1.0f;
    rh->ray.time[i] = 0.0f;
    rh->ray.mask[i] = ray_mask;
    rh->ray.id[i] = static_cast<unsigned>(i);
    rh->ray.flags[i] = 0;
  }
}

// A shaded packet's lanes in packet-local arrays (one vector store each),
// for the lane-by-lane stores at a ragged image edge (read back lane by
// lane, which store forwarding serves).
template <int N>
struct PacketLanes {
  alignas(64) float z[N], nocs[3][N], normal[3][N], inc[N];
  alignas(64) uint16_t inst[N], cat[N], part[N];
};

// Stores the lanes of `s` in `in_tile` (lane i is pixel (px + i % 4,
// py + i / 4) of `t`'s image coordinates) one by one.
template <int N>
void StoreLanes(const PacketTargets& t, int px, int py, unsigned in_tile, const PacketLanes<N>& s) {
  for (int i = 0; i < N; ++i) {
    if (!((in_tile >> i) & 1)) continue;
    const size_t p = static_cast<size_t>(py + i / 4) * t.width + px + i % 4;
    t.depth[p] = s.z[i];
    if (t.inst_map) {
      t.inst_map[p] = s.inst[i];
      t.cat_map[p] = s.cat[i];
      if (t.part_map) t.part_map[p] = s.part[i];
    }
    if (t.nocs) {
      for (int k = 0; k < 3; ++k) t.nocs[3 * p + k] = s.nocs[k][i];
    }
    if (t.normals) {
      for (int k = 0; k < 3; ++k) t.normals[3 * p + k] = s.normal[k][i];
      t.incidence[p] = s.inc[i];
    }
  }
}

// The full pass's staging band (RenderTiles16, RenderTiles8): one packet row
// of a tile (`rows` image rows x 4 * packets pixels) shaded into band images
// in the frame's layouts, whose completed 64-byte lines are then copied to
// the frame with streaming stores while still in L1 (see RenderTiles16).
class StagingBand {
 public:
  // Band images for the outputs `frame` asks for. Left uninitialised
  // (new T[n]): every band pixel that is read is written first.
  StagingBand(const PacketTargets& frame, int tile_width, int packets, int rows)
      : frame_(frame), tile_width_(tile_width) {
    const size_t band = static_cast<size_t>(packets) * 4 * rows;
    f_.reset(new float[band * 8 + 16]);
    u_.reset(new uint16_t[band * 3 + 32]);
    band_.width = tile_width;
    band_.depth = f_.get();
    band_.incidence = frame.incidence ? f_.get() + band : nullptr;
    band_.nocs = frame.nocs ? f_.get() + 2 * band : nullptr;
    band_.normals = frame.normals ? f_.get() + 5 * band : nullptr;
    band_.inst_map = frame.inst_map ? u_.get() : nullptr;
    band_.cat_map = frame.inst_map ? u_.get() + band : nullptr;
    band_.part_map = frame.part_map ? u_.get() + 2 * band : nullptr;
    Add(frame.depth, band_.depth, 1);
    Add(frame.incidence, band_.incidence, 1);
    Add(frame.nocs, band_.nocs, 3);
    Add(frame.normals, band_.normals, 3);
    Add(frame.inst_map, band_.inst_map, 1);
    Add(frame.cat_map, band_.cat_map, 1);
    Add(frame.part_map, band_.part_map, 1);
  }

  // Where the packets of the packet row at (x0, y0) are shaded.
  const PacketTargets& Targets(int x0, int y0) {
    band_.x0 = x0;
    band_.y0 = y0;
    std::memset(copied_, 0, sizeof(copied_));
    return band_;
  }

  // After the columns [x0, x_shaded) of the current packet row (band row r is
  // image row y0 + r, r < rows) are shaded: copies each channel's whole
  // 64-byte lines up to x_shaded, or everything at the row's end (x_shaded ==
  // x_end), with copy(dst, src, bytes) (CopyStreaming of the kernel file).
  template <typename Copy>
  void CopyOut(int rows, int x_shaded, int x_end, Copy&& copy) {
    const bool row_end = x_shaded == x_end;
    for (int c = 0; c < num_channels_; ++c) {
      const Channel& ch = channels_[c];
      const size_t shaded = static_cast<size_t>(x_shaded - band_.x0) * ch.bytes;
      for (int r = 0; r < rows; ++r) {
        char* dst =
            ch.dst + (static_cast<size_t>(band_.y0 + r) * frame_.width + band_.x0) * ch.bytes;
        const char* src = ch.src + static_cast<size_t>(r) * tile_width_ * ch.bytes;
        size_t upto = shaded;
        if (!row_end) {  // up to the last line boundary
          const uintptr_t start = reinterpret_cast<uintptr_t>(dst);
          const uintptr_t line_end = (start + shaded) & ~uintptr_t{63};
          upto = line_end > start ? line_end - start : 0;
        }
        if (upto > copied_[c][r]) {
          copy(dst + copied_[c][r], src + copied_[c][r], upto - copied_[c][r]);
          copied_[c][r] = upto;
        }
      }
    }
  }

 private:
  static constexpr int kMaxRows = 4;
  // A band channel: frame image, band image, bytes per pixel.
  struct Channel {
    char* dst;
    const char* src;
    int bytes;
  };
  template <typename T>
  void Add(T* dst, const T* src, int per_pixel) {
    if (dst) {
      channels_[num_channels_++] = {reinterpret_cast<char*>(dst),
                                    reinterpret_cast<const char*>(src),
                                    static_cast<int>(sizeof(T)) * per_pixel};
    }
  }

  PacketTargets frame_, band_;
  int tile_width_;
  std::unique_ptr<float[]> f_;
  std::unique_ptr<uint16_t[]> u_;
  Channel channels_[7];
  int num_channels_ = 0;
  size_t copied_[7][kMaxRows];  // bytes of each channel's band rows already copied
};

// The amodal pass's tracing with N-wide packets (TraceAmodal16,
// TraceAmodal8): the lanes that want(u, v, in_tile bits, tnear[N]) selects
// among the N pixels (u + i, v) are packed, in pixel order within each
// tile, into dense packets (a box's unknown pixels are sparse: ~6 of 16
// lanes), traced kBatch packets at a time before their hits are read (see
// TraceTiles16) with intersect(valid, scene, context, rayhit); then
// hits[(v - by0) * bw + (u - bx0)] = 0 for a miss, else face_parts[face] + 1
// (1 when face_parts is null; face by the tie rule, HitFace). Each ray is
// the pixel's own (same direction and tnear as unpacked), and packing never
// crosses a tile, so the result does not depend on how TBB splits the tiles.
template <int N, int kBatch, typename RayHitN, typename Want, typename Intersect>
void TraceAmodalPacked(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                       Want&& want, Intersect&& intersect, const InstanceInfo& info,
                       const uint16_t* face_parts, uint16_t* hits, int bx0, int by0, int bw,
                       unsigned ray_mask) {
  struct alignas(64) Slot {
    RayHitN rh;
    int valid[N];
    int u[N], v[N];
    int lanes;
  };
  const std::unique_ptr<Slot[]> slots(new Slot[kBatch]);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (int j = 0; j < kBatch; ++j) InitFixedRayFields<N>(&slots[j].rh, ray_mask);
  int queued = 0;   // slots traced, hits not read yet
  int filling = 0;  // lanes of slots[queued] set up so far
  auto flush = [&] {
    for (int j = 0; j < queued; ++j) {
      const Slot& slot = slots[j];
      const RayHitN& rh = slot.rh;
      for (int i = 0; i < slot.lanes; ++i) {
        uint16_t label = 0;
        if (rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
          label = face_parts
                      ? face_parts[HitFace(info, rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i],
                                           rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.tfar[i])] +
                            1
                      : 1;
        }
        hits[static_cast<size_t>(slot.v[i] - by0) * bw + (slot.u[i] - bx0)] = label;
      }
    }
    queued = 0;
  };
  auto emit = [&] {  // trace slots[queued] with its `filling` lanes
    if (!filling) return;
    Slot& slot = slots[queued];
    for (int i = 0; i < N; ++i) {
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
    intersect(slot.valid, scene, &context, &slot.rh);
    filling = 0;
    if (++queued == kBatch) flush();
  };
  for (int t = begin; t < end; ++t) {
    int tx0, ty0, tx1, ty1;
    grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
    for (int v = ty0; v < ty1; ++v) {
      for (int px = tx0; px < tx1; px += N) {
        const int cols = std::min(tx1 - px, N);
        const unsigned in_mask = (1u << cols) - 1;  // N <= 16
        alignas(64) float tnear[N];
        const unsigned lanes = want(px, v, in_mask, tnear);
        for (unsigned b = lanes; b; b &= b - 1) {
          const int i = __builtin_ctz(b);
          Slot& slot = slots[queued];
          const int u = px + i;
          slot.u[filling] = u;
          slot.v[filling] = v;
          slot.rh.ray.dir_x[filling] = gen.Dx(u);
          slot.rh.ray.dir_y[filling] = gen.Dy(v);
          slot.rh.ray.tnear[filling] = tnear[i];
          if (++filling == N) emit();
        }
      }
    }
    emit();  // packets never span two tiles
  }
  flush();
}

}  // namespace
}  // namespace rbpsim::renderer
