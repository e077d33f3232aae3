#pragma once
// Internal to rbpsim_renderer: per-packet shading of the full pass with SSE,
// for any x86-64 CPU (portable_shading.cc).

#include <cstddef>

#include "renderer/packet_tracing.h"
#include "renderer/raycaster_impl.h"
#include "renderer/visible_stats.h"

namespace rbpsim::renderer {

// Shades the traced N-wide packet at (px, py) (lane i is pixel
// (px + i % kW, py + i / kW); lanes with in_tile[i] == 0 are outside the
// image) into the images of `t` (null = not wanted; t.depth is always
// written). info_table says what each instance geomID means; visible pixels
// are added to `local` (null = no statistics; part_offset[k] = object k's
// first part counter). A packet wholly on a support plane needs one normal,
// a packet wholly on one object one look-up.
// The hit face's plane in camera coordinates, w . p = c (hit_geometry.h):
// w[3] and *c from the instance's terms and the face's record.
void CameraPlane(const InstanceInfo& info, const float* record, double* w, double* c);

// The depth of a hit, and its NOCS value (nocs[3], null = not wanted), by
// the fixed formula of hit_geometry.h: `info` is the hit instance, `record`
// the hit face's MeshRecord record, (dx, dy, 1) the ray and tfar Embree's
// hit distance.
void RefineHit(const InstanceInfo& info, const float* record, float dx, float dy, float tfar,
               float* depth, float* nocs);

// The tie rule (hit_geometry.h). MayTie: whether a hit on `record`'s face
// with Embree's barycentrics (u, v) may lie within the tie distance of an
// edge (never on a one_plane mesh, whose faces all give the same bits).
// ResolveTie: of the faces around the edges and vertices within the tie
// distance of the hit point (faces reached from `prim` through them), the
// one whose plane the ray meets first, the lowest face id among equal t.
// HitFace: prim, or ResolveTie's face where MayTie.
bool MayTie(const InstanceInfo& info, const float* record, float u, float v);
unsigned ResolveTie(const InstanceInfo& info, unsigned prim, float dx, float dy, float tfar);
unsigned HitFace(const InstanceInfo& info, unsigned prim, float u, float v, float dx, float dy,
                 float tfar);

template <int N>
void ShadePacketPortable(const PacketTargets& t, int px, int py, const int* in_tile,
                         const typename Packet<N>::RayHit& rh, const InstanceInfo* info_table,
                         VisibleStats* local, const size_t* part_offset);

}  // namespace rbpsim::renderer
