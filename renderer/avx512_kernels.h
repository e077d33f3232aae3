#pragma once
// Internal to rbpsim_renderer: the AVX-512 kernels (16-wide packets set up
// and shaded in AVX-512 registers). They are defined in avx512_full_pass.cc
// and avx512_amodal.cc, the only files compiled with -mavx512f/bw/dq/vl, and
// may be called only when Raycaster::Impl::avx512 is set (the CPU has
// AVX-512 F/BW/DQ/VL, checked at run time). Declared with plain types, so
// that the callers keep the baseline ISA. Each computes the same bits as the
// portable code (same IEEE operations in the same order, no FMA), which the
// Avx512PathEqualsPortablePath test checks.

#include <embree3/rtcore.h>

#include <cstddef>
#include <cstdint>

#include "renderer/packet_tracing.h"
#include "renderer/raycaster_impl.h"
#include "renderer/visible_stats.h"

namespace rbpsim::renderer {

// ---- avx512_full_pass.cc -------------------------------------------------

// The full pass with every output `frame` asks for, over tiles [begin, end)
// of `grid` (as wide as the image, or kBandWidth): shades each packet (table = what each
// instance geomID means) and adds its visible pixels to `local` (null = no
// statistics; part_offset[k] = object k's first part counter).
void RenderTiles16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                   const PacketTargets& frame, const InstanceInfo* table, VisibleStats* local,
                   const size_t* part_offset);

// A coherent intersect context (camera rays through neighbouring pixels).
RTCIntersectContext CoherentContext16();

// Sets the ray fields that no camera packet changes: origin 0, dir_z 1,
// time 0, all mask bits, id = lane, flags 0. Embree writes only tfar and the
// hit, so a packet buffer needs this once, not per trace.
void InitFixedRayFields16(RTCRayHit16* rh);

// The depth-only pass: depth[v * width + u] = z of the hit (hit_geometry.h;
// table = what each instance geomID means), 0 for a miss.
void TraceDepth16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                  const InstanceInfo* table, float* depth, int width);

// The benchmark's bare loop: the same packets, nothing written.
// \return the number of rays that hit.
int64_t TraceBare16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end);

// ---- avx512_amodal.cc -----------------------------------------------------

// What the amodal pass knows about one object's box before tracing it
// (AmodalPass fills it): the full frame's depth and instance maps, the hull
// span of each box row, and the ray-versus-bbox test.
struct AmodalCull {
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
  // Support planes the object lies wholly in front of (AddPlanesInFront): where
  // the frame saw such a plane (a support pixel whose point lies on it) the
  // ray goes behind the plane, away from the object: a known miss.
  static constexpr int kMaxPlanes = 4;
  int num_planes = 0;
  float plane[kMaxPlanes][4] = {};  // (n, c): n . p = c on the plane, n towards the camera
  // A frame point at depth d is on a plane when |n . p - c| <= this (10 um
  // at 1 m: ~100 x the float rounding of Embree's plane hit and of the test).
  static constexpr float kOnPlaneRelative = 1e-5f;
  static constexpr float kOnPlaneAbsolute = 1e-7f;

  // Of the 16 pixels (u + i, v) (lanes i in `in_tile`), the ones that must
  // be traced, with their tnear in tnear_out[16] (one 64-byte store). Same
  // decisions and the same float product as the amodal pass's scalar
  // want(), a few vector operations instead of 16 branchy calls.
  uint16_t Want16(int u, int v, uint16_t in_tile, float* tnear_out) const;
};

// Traces the lanes that cull.Want16 selects in tiles [begin, end) of `grid`
// (an object's box, in a scene where rays with `ray_mask` see only it,
// instance `info`) and writes, for each traced pixel (u, v),
// hits[(v - by0) * bw + (u - bx0)] = 0 for a miss, else face_parts[face] + 1
// (1 when face_parts is null; face by the tie rule, HitFace).
void TraceAmodal16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                   const AmodalCull& cull, const InstanceInfo& info, const uint16_t* face_parts,
                   uint16_t* hits, int bx0, int by0, int bw, unsigned ray_mask);

// The amodal pass's per-box bookkeeping, 32 pixels per step (integer work:
// the same results as the scalar loops).
// hit_row[u] = part_row[u] (or 1 without parts) where inst_row[u] == id, u in [u0, u1).
void FillKnownHits16(const uint16_t* inst_row, const uint16_t* part_row, uint16_t* hit_row, int u0,
                     int u1, uint16_t id);

// Over a row of n hit labels (0 = miss): the count, first and last hit
// (-1 when none), 1 in mask_row (null = none; zeros on entry, since whole
// 32-pixel steps are stored with their zeros) at the hits, and per label
// p in [1, num_parts] ++part_count[p - 1].
void CountHitRow16(const uint16_t* row, int n, uint8_t* mask_row, int num_parts,
                   int64_t* part_count, int* count, int* first, int* last);

}  // namespace rbpsim::renderer
