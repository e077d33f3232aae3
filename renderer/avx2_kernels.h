#pragma once
// Internal to rbpsim_renderer: the AVX2 kernels (8-wide packets of 4x2
// pixels set up and shaded in AVX2 registers), for CPUs with AVX2 but not
// AVX-512 (most laptops and CI runners). They are defined in
// avx2_full_pass.cc and avx2_amodal.cc, the only files compiled with -mavx2,
// and may be called only when Raycaster::Impl::avx2 is set (the CPU has AVX2,
// checked at run time). Declared with plain types, so that the callers keep
// the baseline ISA. Each computes the same bits as the portable code (the
// same IEEE operations in the same order; no FMA: the files are built
// without -mfma and with -ffp-contract=off), which
// renderer/cross_path_test checks.

#include <embree3/rtcore.h>

#include <cstddef>
#include <cstdint>

#include "renderer/avx512_kernels.h"  // AmodalCull
#include "renderer/packet_tracing.h"
#include "renderer/raycaster_impl.h"
#include "renderer/visible_stats.h"

namespace rbpsim::renderer {

// ---- avx2_full_pass.cc ---------------------------------------------------

// The full pass with every output `frame` asks for, over tiles [begin, end)
// of `grid` (as wide as the image, or kBandWidth): traces the 8-wide packets
// of a packet row in batches, shades each packet (table = what each instance
// geomID means) into a staging band, streams the band to the images, and
// adds the visible pixels to `local` (null = no statistics; part_offset[k]
// = object k's first part counter). RenderTiles16's design on AVX2.
void RenderTiles8(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                  const PacketTargets& frame, const InstanceInfo* table, VisibleStats* local,
                  const size_t* part_offset);

// The depth-only pass: depth[v * width + u] = z of the hit (hit_geometry.h),
// 0 for a miss.
void TraceDepth8(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                 const InstanceInfo* table, float* depth, int width);

// The benchmark's bare loop with this path's ray set-up and batching: the
// same packets, nothing written. \return the number of rays that hit.
int64_t TraceBare8(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end);

// ---- avx2_amodal.cc -------------------------------------------------------

// TraceAmodal16 with 8-wide packets: the lanes AmodalCull::Want16's tests
// select, 8 pixels of a row at a time, packed densely within each tile and
// traced in batches; hits as TraceAmodal16 writes them.
void TraceAmodal8(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                  const AmodalCull& cull, const InstanceInfo& info, const uint16_t* face_parts,
                  uint16_t* hits, int bx0, int by0, int bw, unsigned ray_mask);

// FillKnownHits16 and CountHitRow16 (avx512_kernels.h) on AVX2, 16 pixels
// per step: the same results.
void FillKnownHits8(const uint16_t* inst_row, const uint16_t* part_row, uint16_t* hit_row, int u0,
                    int u1, uint16_t id);
void CountHitRow8(const uint16_t* row, int n, uint8_t* mask_row, int num_parts, int64_t* part_count,
                  int* count, int* first, int* last);

}  // namespace rbpsim::renderer
