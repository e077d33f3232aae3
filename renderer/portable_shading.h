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

template <int N>
void ShadePacketPortable(const PacketTargets& t, int px, int py, const int* in_tile,
                         const typename Packet<N>::RayHit& rh, const InstanceInfo* info_table,
                         VisibleStats* local, const size_t* part_offset);

}  // namespace rbpsim::renderer
