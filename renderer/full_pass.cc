// The visible-surface pass of a frame (Raycaster::Impl::RenderN): every
// pixel's depth, labels, NOCS, normals and incidence, the visible-pixel
// statistics, then the amodal pass; and the benchmark's bare loop
// (TraceBareN) over the same packets. Dispatches per TBB task to the
// AVX-512 kernels (16-wide packets on a CPU with AVX-512), the AVX2 kernels
// (8-wide packets on a CPU with AVX2) or to the portable tracer and shading.

#include <tbb/blocked_range.h>

#include <atomic>
#include <mutex>

#include "core/parallel.h"
#include "renderer/avx2_kernels.h"
#include "renderer/avx512_kernels.h"
#include "renderer/packet_tracing.h"
#include "renderer/portable_shading.h"
#include "renderer/raycaster_impl.h"
#include "renderer/visible_stats.h"

namespace rbpsim::renderer {
namespace {

template <typename T>
void Ensure(Image<T>* image, int w, int h, int c, bool wanted) {
  if (!wanted) {
    *image = Image<T>();
  } else if (image->width != w || image->height != h || image->channels != c) {
    *image = Image<T>(w, h, c);  // every pixel is written by the pass
  }
}

}  // namespace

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
  // The AVX-512 full pass works in tiles as wide as the image, or kBandWidth
  // wide for images wider than kMaxBandWidth (RenderTiles16).
  // The AVX2 full pass (8-wide packets) likewise.
  const bool vector_path = (N == 16 && avx512) || (N == 8 && avx2);
  const bool staged = vector_path && (labels || options.nocs || options.normals);
  const int band_w = w <= kMaxBandWidth ? w : kBandWidth;
  const TileGrid grid{0, 0, w, h, options.tile_size, staged ? band_w : 0};
  float* depth = frame->depth.data.data();
  uint16_t* inst_map = labels ? frame->instance_ids.data.data() : nullptr;
  uint16_t* cat_map = labels ? frame->category_ids.data.data() : nullptr;
  uint16_t* part_map = frame->part_ids.empty() ? nullptr : frame->part_ids.data.data();
  float* nocs = options.nocs ? frame->nocs.data.data() : nullptr;
  float* normals = options.normals ? frame->normals.data.data() : nullptr;
  float* incidence = options.normals ? frame->incidence.data.data() : nullptr;
  const bool depth_only = !labels && !nocs && !normals;
  const InstanceInfo* info_table = infos.data();
  const bool single_rays = packet_width == 1;
  PacketTargets targets;
  targets.width = w;
  targets.depth = depth;
  targets.inst_map = inst_map;
  targets.cat_map = cat_map;
  targets.part_map = part_map;
  targets.nocs = nocs;
  targets.normals = normals;
  targets.incidence = incidence;

  VisibleStats visible(stats ? num_objects : 0, part_offset[num_objects]);
  std::mutex merge;
  ParallelFor(tbb::blocked_range<int>(0, grid.count()), [&](const tbb::blocked_range<int>& r) {
    FlushDenormalsScope ftz;
    VisibleStats local(stats ? num_objects : 0, part_offset[num_objects]);
    if (depth_only) {
      if constexpr (N == 16) {
        if (avx512) {
          TraceDepth16(top.scene, gen, grid, r.begin(), r.end(), info_table, depth, w);
          return;
        }
      }
      if constexpr (N == 8) {
        if (avx2) {
          TraceDepth8(top.scene, gen, grid, r.begin(), r.end(), info_table, depth, w);
          return;
        }
      }
      TraceTiles<N>(
          top.scene, gen, grid, r.begin(), r.end(), AllPixels(),
          [&](int px, int py, const int* in_tile, const int*, const RayHit& rh) {
            for (int i = 0; i < N; ++i) {
              if (!in_tile[i]) continue;
              float z = 0.0f;
              if (rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
                const InstanceInfo& info = info_table[rh.hit.instID[0][i]];
                const unsigned prim = HitFace(info, rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i],
                                              rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.tfar[i]);
                RefineHit(info, info.mesh->face_records + MeshRecord::kRecord * size_t{prim},
                          rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.tfar[i], &z, nullptr);
              }
              depth[static_cast<size_t>(py + i / kW) * w + px + i % kW] = z;
            }
          },
          0xFFFFFFFFu, single_rays);
    } else if (staged && N == 16) {
      RenderTiles16(top.scene, gen, grid, r.begin(), r.end(), targets, info_table,
                    stats ? &local : nullptr, part_offset.data());
    } else if (staged) {
      RenderTiles8(top.scene, gen, grid, r.begin(), r.end(), targets, info_table,
                   stats ? &local : nullptr, part_offset.data());
    } else {
      TraceTiles<N>(
          top.scene, gen, grid, r.begin(), r.end(), AllPixels(),
          [&](int px, int py, const int* in_tile, const int*, const RayHit& rh) {
            ShadePacketPortable<N>(targets, px, py, in_tile, rh, info_table,
                                   stats ? &local : nullptr, part_offset.data());
          },
          0xFFFFFFFFu, single_rays);
    }
    if (stats) {
      std::lock_guard<std::mutex> lock(merge);
      visible.Merge(local);
    }
  });

  if (stats) {
    visible.WriteTo(scene, part_offset, &frame->objects);
    AmodalPass<N>(infos, camera, options, top.scene, frame);
  }
  if (!options.labels) {  // computed only for the statistics
    // Named temporaries, not `= {}`: clang 14 compiles `member = {}` inside a
    // template (RenderN<N>) to a call of Image<uint16_t>'s destructor without
    // ever emitting it (undefined at link; GCC is fine). Same frames.
    frame->instance_ids = LabelImage();
    frame->category_ids = LabelImage();
    frame->part_ids = LabelImage();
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
  const bool single_rays = packet_width == 1;
  std::atomic<int64_t> total{0};
  ParallelFor(tbb::blocked_range<int>(0, grid.count()), [&](const tbb::blocked_range<int>& r) {
    FlushDenormalsScope ftz;
    if constexpr (N == 16) {
      if (avx512) {
        total += TraceBare16(top.scene, gen, grid, r.begin(), r.end());
        return;
      }
    }
    if constexpr (N == 8) {
      if (avx2) {
        total += TraceBare8(top.scene, gen, grid, r.begin(), r.end());
        return;
      }
    }
    int64_t hits = 0;
    TraceTiles<N>(
        top.scene, gen, grid, r.begin(), r.end(), AllPixels(),
        [&hits](int, int, const int* in_tile, const int*, const RayHit& rh) {
          for (int i = 0; i < N; ++i) {
            hits += in_tile[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
          }
        },
        0xFFFFFFFFu, single_rays);
    total += hits;
  });
  return total.load();
}

template void Raycaster::Impl::RenderN<4>(const RenderScene&, const Camera&, const RenderOptions&,
                                          Frame*) const;
template void Raycaster::Impl::RenderN<8>(const RenderScene&, const Camera&, const RenderOptions&,
                                          Frame*) const;
template void Raycaster::Impl::RenderN<16>(const RenderScene&, const Camera&, const RenderOptions&,
                                           Frame*) const;
template int64_t Raycaster::Impl::TraceBareN<4>(const RenderScene&, const Camera&,
                                                const RenderOptions&) const;
template int64_t Raycaster::Impl::TraceBareN<8>(const RenderScene&, const Camera&,
                                                const RenderOptions&) const;
template int64_t Raycaster::Impl::TraceBareN<16>(const RenderScene&, const Camera&,
                                                 const RenderOptions&) const;

}  // namespace rbpsim::renderer
