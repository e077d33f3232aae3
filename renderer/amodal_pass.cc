// The amodal pass of a frame (Raycaster::Impl::AmodalPass): each object
// rendered alone over its projected bbox in the enlarged image (BOP's
// px_count_all, bbox_obj, visib_fract, amodal mask, per-part counts). Most
// pixels are answered from the full frame; only the rest are traced, with a
// ray mask that only the object answers. The AVX-512 kernels
// (avx512_amodal.cc) and the AVX2 ones (avx2_amodal.cc) pick, pack and count
// the same pixels as the portable code here.

#include <tbb/blocked_range.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "core/parallel.h"
#include "renderer/avx2_kernels.h"
#include "renderer/avx512_kernels.h"
#include "renderer/packet_tracing.h"
#include "renderer/portable_shading.h"
#include "renderer/raycaster_impl.h"
#include "renderer/screen_hull.h"

namespace rbpsim::renderer {

namespace {

// Which kernels do the amodal pass's per-box row loops (FillKnownHits,
// CountTile): the same results on every choice.
enum class RowKernels { kPortable, kAvx512, kAvx2 };

// A support plane in the camera frame: n . p = c on it, n unit and towards
// the camera (the camera's side has n . p > c).
struct SupportPlane {
  Vec3d n;
  double c;
};

// The frame's support planes (flat support instances) that the camera does
// not lie on.
std::vector<SupportPlane> SupportPlanes(const std::vector<InstanceInfo>& infos) {
  std::vector<SupportPlane> planes;
  for (const InstanceInfo& info : infos) {
    if (!info.flat) continue;
    const Vec3d n = info.flat_normal.cast<double>().normalized();
    const double c = n.dot(info.translation.cast<double>());
    if (!n.allFinite() || std::abs(c) < 1e-9) continue;
    planes.push_back(c < 0 ? SupportPlane{n, c} : SupportPlane{-n, -c});
  }
  return planes;
}

// Of `planes`, those that every corner (camera frame) of an object's bbox
// lies in front of, up to rounding (2 um): beyond such a plane the object is
// nowhere, so a ray whose frame hit lies on the plane cannot meet it later.
// An object resting on the table qualifies; one sunk into it does not.
void AddPlanesInFront(const std::vector<SupportPlane>& planes, const std::vector<Vec3d>& corners,
                      AmodalCull* cull) {
  for (const SupportPlane& plane : planes) {
    if (cull->num_planes == AmodalCull::kMaxPlanes) break;
    double lowest = 1e300;
    for (const Vec3d& p : corners) lowest = std::min(lowest, plane.n.dot(p) - plane.c);
    if (lowest < -(2e-6 + 1e-6 * std::abs(plane.c))) continue;
    float* q = cull->plane[cull->num_planes++];
    for (int a = 0; a < 3; ++a) q[a] = static_cast<float>(plane.n[a]);
    q[3] = static_cast<float>(plane.c);
  }
}

// Whether the frame's point at depth d along (dx, dy, 1) lies on plane q of
// `cull` (the scalar form of AmodalCull::Want16's test).
bool OnPlane(const AmodalCull& cull, int q, float d, float dx, float dy) {
  const float* p = cull.plane[q];
  const float dist = (p[0] * dx + p[1] * dy + p[2]) * d - p[3];
  return std::abs(dist) <= d * AmodalCull::kOnPlaneRelative + AmodalCull::kOnPlaneAbsolute;
}

// What every object's amodal work reads of the full frame: the camera
// image and its depth, instance and part maps.
struct FrameMaps {
  int w = 0, h = 0;
  const float* depth = nullptr;
  const uint16_t* inst_map = nullptr;
  const uint16_t* part_map = nullptr;  // null when the frame has no part labels
  bool InImage(int u, int v) const { return u >= 0 && v >= 0 && u < w && v < h; }
};

// The pixel range the amodal pass covers: the image enlarged by
// RenderOptions::amodal_margin on every side (BOP counts the truncated part
// of an object too), [x0, x1) x [y0, y1).
struct AmodalLimits {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  AmodalLimits(const Camera& camera, double margin)
      : x0(-static_cast<int>(std::ceil(margin * camera.width))),
        y0(-static_cast<int>(std::ceil(margin * camera.height))),
        x1(camera.width - x0),
        y1(camera.height - y0) {}
};

// An object's projected mesh bbox: the screen box to render it over, the
// hull of its corners and the depth beyond which it is nowhere.
struct ScreenBounds {
  // false: a corner lies at or behind the camera plane, the projection is
  // unbounded and the box is the whole limit (no hull, no depth bound).
  bool bounded = true;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // the screen box, [x0, x1) x [y0, y1)
  std::vector<Vec2d> corners;          // projected corners (bounded only)
  std::vector<Vec3d> corners_3d;       // camera frame (bounded only)
  float z_beyond = 0.0f;               // rays starting beyond this cannot hit
};

// Screen bbox of the 8 corners of the mesh bbox of `info`.
ScreenBounds ProjectBounds(const InstanceInfo& info, const Camera& camera,
                           const AmodalLimits& lim) {
  ScreenBounds b;
  b.x0 = lim.x0;
  b.y0 = lim.y0;
  b.x1 = lim.x1;
  b.y1 = lim.y1;
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300, zmax = -1e300;
  for (int c = 0; c < 8; ++c) {
    const Vec3f corner((c & 1) ? info.mesh->hi.x() : info.mesh->lo.x(),
                       (c & 2) ? info.mesh->hi.y() : info.mesh->lo.y(),
                       (c & 4) ? info.mesh->hi.z() : info.mesh->lo.z());
    const Vec3d p = (info.linear * corner + info.translation).cast<double>();
    b.corners_3d.push_back(p);
    if (!(p.z() > 1e-6)) {
      b.bounded = false;
      break;
    }
    const double u = camera.fx * p.x() / p.z() + camera.cx;
    const double v = camera.fy * p.y() / p.z() + camera.cy;
    zmax = std::max(zmax, p.z());
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
    b.corners.emplace_back(u, v);
  }
  if (!b.bounded) {
    b.z_beyond = std::numeric_limits<float>::infinity();
    return b;
  }
  // Every point of the object has depth <= zmax, so a ray starting beyond
  // it cannot hit (a wide margin covers the float rounding of the instance
  // transform and of Embree's hit distance; closer rays are traced).
  b.z_beyond = static_cast<float>(zmax * (1.0 + 1e-3) + 1e-4);
  // Pixel centres inside [umin, umax], plus one pixel for float rounding.
  auto clamp = [](double x, int lo, int hi) {
    return static_cast<int>(std::max<double>(lo, std::min<double>(hi, x)));
  };
  b.x0 = clamp(std::floor(umin) - 1, lim.x0, lim.x1);
  b.x1 = clamp(std::ceil(umax) + 2, lim.x0, lim.x1);
  b.y0 = clamp(std::floor(vmin) - 1, lim.y0, lim.y1);
  b.y1 = clamp(std::ceil(vmax) + 2, lim.y0, lim.y1);
  return b;
}

// One object's amodal work: its box, what culls its rays, and its hits.
struct AmodalJob {
  size_t k = 0;
  int bx0 = 0, by0 = 0, bw = 0, bh = 0;
  std::vector<int> span_lo, span_hi;  // hull.Inside per box row as a span
  AmodalCull cull;                    // its span pointers point into this job
  std::vector<uint16_t> hits;         // 0 = miss, else part label + 1 (1 without parts)
  SceneHandle alone;                  // a one-instance scene, past the ray-mask bits
  RTCScene scene = nullptr;
  unsigned ray_mask = 0xFFFFFFFFu;
  TileGrid grid{};
  int first_item = 0;  // its first tile among all jobs' tiles
  bool InHull(int u, int v) const { return u >= span_lo[v - by0] && u <= span_hi[v - by0]; }
};

// The job of object k over its non-empty screen box `b`: the box, the hull
// spans of its rows, the hit buffer, its tiles and what culls its rays. The
// caller picks the scene and ray mask it is traced with.
std::unique_ptr<AmodalJob> NewJob(size_t k, const InstanceInfo& info, const ScreenBounds& b,
                                  const std::vector<SupportPlane>& planes, const FrameMaps& maps,
                                  const RayGen& gen, int tile_size, bool wide_tiles) {
  auto job = std::make_unique<AmodalJob>();
  job->k = k;
  job->bx0 = b.x0;
  job->by0 = b.y0;
  job->bw = b.x1 - b.x0;
  job->bh = b.y1 - b.y0;
  // The object lies inside its bbox, so every pixel it covers lies inside
  // the convex hull of the 8 projected corners: pixels of the screen box
  // outside the hull are known misses and are not traced.
  const HullTest hull(b.bounded ? ConvexHull(b.corners) : std::vector<Vec2d>());
  job->span_lo.resize(job->bh);
  job->span_hi.resize(job->bh);
  for (int j = 0; j < job->bh; ++j) {
    hull.RowSpan(b.y0 + j, b.x0, b.x1, &job->span_lo[j], &job->span_hi[j]);
  }
  job->hits.assign(static_cast<size_t>(job->bw) * job->bh, 0);
  // The AVX-512 and AVX2 passes read the frame's depth and ids 16 or 8
  // pixels of a row at a time: in tiles as wide as the box, they read each
  // image row front to back (what the hardware prefetchers follow), and pack
  // the lanes to trace over the whole width (a ray's hit does not depend on
  // the other lanes of its packet, so the frame is the same).
  job->grid = TileGrid{b.x0, b.y0, b.x1, b.y1, tile_size, wide_tiles ? job->bw : 0};
  AmodalCull& cull = job->cull;
  cull.w = maps.w;
  cull.h = maps.h;
  cull.depth = maps.depth;
  cull.inst_map = maps.inst_map;
  cull.id = info.instance_id;
  cull.z_beyond = b.z_beyond;
  cull.by0 = b.y0;
  cull.span_lo = job->span_lo.data();
  cull.span_hi = job->span_hi.data();
  cull.gen = &gen;
  cull.bounded = b.bounded;
  if (b.bounded) {
    AddPlanesInFront(planes, b.corners_3d, &cull);
    // The ray in mesh units: p_mesh = L^-1 (p_cam - t), L = R * scale.
    const Mat3d inv = info.linear.cast<double>().inverse();
    const Vec3d o = -(inv * info.translation.cast<double>());
    const Vec3d lo = info.mesh->lo.cast<double>(), hi = info.mesh->hi.cast<double>();
    const double margin = 1e-3 * (hi - lo).norm() + 1e-6;
    for (int a = 0; a < 3; ++a) {
      for (int c = 0; c < 3; ++c) cull.m[a][c] = static_cast<float>(inv(a, c));
      cull.o[a] = static_cast<float>(o[a]);
      cull.lo[a] = static_cast<float>(lo[a] - margin);
      cull.hi[a] = static_cast<float>(hi[a] + margin);
    }
  }
  return job;
}

// Traces the unknown pixels of tile t of `job` with the portable tracer
// (the AVX-512 twin is TraceAmodal16) and writes their labels into job.hits.
template <int N>
void TraceTilePortable(const AmodalJob& job, int t, const InstanceInfo& info, const FrameMaps& maps,
                       const RayGen& gen, bool single_rays, std::vector<uint16_t>* hits) {
  using RayHit = typename Packet<N>::RayHit;
  constexpr int kW = Packet<N>::kW;
  const MeshRecord& mesh = *info.mesh;
  const AmodalCull& cull = job.cull;
  const uint16_t id = cull.id;
  const float* depth = maps.depth;
  const uint16_t* inst_map = maps.inst_map;
  const int w = maps.w;
  // Where the full frame saw other geometry at depth z, the object
  // cannot be hit before z (the frame would have seen it), so the ray
  // starts just short of z: BVH nodes in front, i.e. most of an object
  // standing on the table, are culled at once. Negative = known
  // answer, not traced.
  auto want = [&](int u, int v) -> float {
    // The known answers first: they are cheaper than the hull test.
    if (!maps.InImage(u, v)) return job.InHull(u, v) ? 0.0f : -1.0f;
    const size_t p = static_cast<size_t>(v) * w + u;
    if (!(depth[p] > 0.0f) || inst_map[p] == id) return -1.0f;
    const float tnear = depth[p] * (1.0f - 1e-5f);
    if (tnear > cull.z_beyond) return -1.0f;  // the frame saw something behind the object
    if (!job.InHull(u, v)) return -1.0f;
    if (inst_map[p] == 0) {  // a support: on a plane the object lies in front of?
      for (int q = 0; q < cull.num_planes; ++q) {
        if (OnPlane(cull, q, depth[p], gen.Dx(u), gen.Dy(v))) return -1.0f;
      }
    }
    return tnear;
  };
  auto on_packet = [&](int px, int py, const int*, const int* valid, const RayHit& rh) {
    for (int i = 0; i < N; ++i) {
      if (!valid[i]) continue;  // known answer, filled in by FillKnownHits
      const int u = px + i % kW, v = py + i / kW;
      uint16_t label = 0;
      if (rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
        label = mesh.num_parts
                    ? mesh.parts[HitFace(info, rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i],
                                         rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.tfar[i])] +
                          1
                    : 1;
      }
      (*hits)[static_cast<size_t>(v - job.by0) * job.bw + (u - job.bx0)] = label;
    }
  };
  TraceTiles<N>(job.scene, gen, job.grid, t, t + 1, want, on_packet, job.ray_mask, single_rays);
}

// The known hits of the tile [tx0, tx1) x [ty0, ty1) of `job`: where the
// full frame sees the object (inside its visible bbox); every other known
// pixel is a miss, as `hits` starts.
void FillKnownHits(const AmodalJob& job, const ObjectStats& stats, int num_parts,
                   const FrameMaps& maps, int tx0, int ty0, int tx1, int ty1, RowKernels kernels,
                   std::vector<uint16_t>* hits) {
  if (stats.bbox_visib.empty()) return;
  const uint16_t id = job.cull.id;
  const int vx0 = std::max(stats.bbox_visib.x, tx0);
  const int vx1 = std::min(stats.bbox_visib.x + stats.bbox_visib.w, tx1);
  const int vy0 = std::max(stats.bbox_visib.y, ty0);
  const int vy1 = std::min(stats.bbox_visib.y + stats.bbox_visib.h, ty1);
  for (int v = vy0; v < vy1 && vx0 < vx1; ++v) {
    const uint16_t* inst_row = maps.inst_map + static_cast<size_t>(v) * maps.w;
    const uint16_t* part_row =
        maps.part_map ? maps.part_map + static_cast<size_t>(v) * maps.w : nullptr;
    uint16_t* hit_row = hits->data() + static_cast<size_t>(v - job.by0) * job.bw - job.bx0;
    if (kernels == RowKernels::kAvx512) {
      FillKnownHits16(inst_row, num_parts ? part_row : nullptr, hit_row, vx0, vx1, id);
      continue;
    }
    if (kernels == RowKernels::kAvx2) {
      FillKnownHits8(inst_row, num_parts ? part_row : nullptr, hit_row, vx0, vx1, id);
      continue;
    }
    for (int u = vx0; u < vx1; ++u) {
      if (inst_row[u] == id) hit_row[u] = num_parts ? part_row[u] : 1;
    }
  }
}

// The counts over one tile of a box (box coordinates).
struct TileCount {
  int64_t count = 0;
  int x0 = std::numeric_limits<int>::max(), y0 = std::numeric_limits<int>::max();
  int x1 = -1, y1 = -1;
  std::vector<int64_t> parts;
  void AddRow(int j, int row_count, int first, int last) {
    if (row_count == 0) return;
    count += row_count;
    x0 = std::min(x0, first);
    x1 = std::max(x1, last);
    y0 = std::min(y0, j);
    y1 = std::max(y1, j);
  }
};

// Counts the hits of the tile [tx0, tx1) x [ty0, ty1) of `job`, row by row,
// and sets its rows of `mask` (box-sized, zeros on entry; null = none).
TileCount CountTile(const AmodalJob& job, int num_parts, int tx0, int ty0, int tx1, int ty1,
                    RowKernels kernels, uint8_t* mask) {
  TileCount tc;
  tc.parts.assign(num_parts, 0);
  const int c0 = tx0 - job.bx0, n = tx1 - tx0;
  for (int j = ty0 - job.by0; j < ty1 - job.by0; ++j) {
    const uint16_t* row = job.hits.data() + static_cast<size_t>(j) * job.bw + c0;
    uint8_t* mask_row = mask ? mask + static_cast<size_t>(j) * job.bw + c0 : nullptr;
    int row_count = 0, first = n, last = -1;
    if (kernels != RowKernels::kPortable) {
      // Labels by compares for a few parts (the categories have 1-4), else one by one.
      const bool few_parts = num_parts <= 16;
      (kernels == RowKernels::kAvx512 ? CountHitRow16 : CountHitRow8)(
          row, n, mask_row, few_parts ? num_parts : 0, tc.parts.data(), &row_count, &first, &last);
      if (row_count && !few_parts) {
        for (int i = first; i <= last; ++i) {
          if (row[i]) ++tc.parts[row[i] - 1];
        }
      }
    } else {
      for (int i = 0; i < n; ++i) {
        if (!row[i]) continue;
        ++row_count;
        first = std::min(first, i);
        last = i;
        if (mask_row) mask_row[i] = 1;
        if (num_parts) ++tc.parts[row[i] - 1];
      }
    }
    tc.AddRow(j, row_count, c0 + first, c0 + last);
  }
  return tc;
}

// Sums the tile counts of `job` into its object's stats: px_count_all,
// part_px_all, bbox_obj and visib_fract (integer sums: the same whatever the
// split into tiles).
void SumTiles(const AmodalJob& job, const std::vector<TileCount>& tile_counts, int num_parts,
              ObjectStats* stats) {
  TileCount total;
  total.parts.assign(num_parts, 0);
  for (int item = job.first_item; item < job.first_item + job.grid.count(); ++item) {
    const TileCount& tc = tile_counts[item];
    total.count += tc.count;
    total.x0 = std::min(total.x0, tc.x0);
    total.y0 = std::min(total.y0, tc.y0);
    total.x1 = std::max(total.x1, tc.x1);
    total.y1 = std::max(total.y1, tc.y1);
    for (size_t p = 0; p < total.parts.size(); ++p) total.parts[p] += tc.parts[p];
  }
  stats->px_count_all = total.count;
  stats->part_px_all = total.parts;
  if (total.count > 0) {
    stats->bbox_obj = {job.bx0 + total.x0, job.by0 + total.y0, total.x1 - total.x0 + 1,
                       total.y1 - total.y0 + 1};
    stats->visib_fract =
        static_cast<double>(stats->px_count_visib) / static_cast<double>(stats->px_count_all);
  }
}

}  // namespace

// Each object rendered alone over its projected bbox, in enlarged-image
// coordinates (BOP counts the truncated part too). Inside the image the full
// frame already answers most pixels: where the object is visible it is hit,
// and where the full-frame ray missed everything it cannot be hit. Only the
// remaining pixels (behind other geometry, or outside the image) are traced,
// with the object's ray mask (AmodalRayMask). The objects are set up one by
// one (cheap: ProjectBounds, NewJob), then every tile of every box is traced,
// filled in and counted in one parallel loop (per-object loops left the
// second thread idle at each object's setup, counting and join), then each
// object's tiles are summed (SumTiles).
template <int N>
void Raycaster::Impl::AmodalPass(const std::vector<InstanceInfo>& infos, const Camera& camera,
                                 const RenderOptions& options, RTCScene top, Frame* frame) const {
  const AmodalLimits lim(camera, options.amodal_margin);
  const RayGen gen(camera, lim.x0, lim.x1, lim.y0, lim.y1);
  FrameMaps maps;
  maps.w = camera.width;
  maps.h = camera.height;
  maps.depth = frame->depth.data.data();
  maps.inst_map = frame->instance_ids.data.data();
  maps.part_map = frame->part_ids.empty() ? nullptr : frame->part_ids.data.data();
  const std::vector<SupportPlane> planes = SupportPlanes(infos);

  // Set-up, object by object.
  std::vector<std::unique_ptr<AmodalJob>> jobs;
  int items = 0;
  for (size_t k = 0; k < frame->objects.size(); ++k) {
    const InstanceInfo& info = infos[k];
    ObjectStats& stats = frame->objects[k];
    const ScreenBounds bounds = ProjectBounds(info, camera, lim);
    if (bounds.x1 <= bounds.x0 || bounds.y1 <= bounds.y0) continue;
    stats.amodal_box = {bounds.x0, bounds.y0, bounds.x1 - bounds.x0, bounds.y1 - bounds.y0};
    std::unique_ptr<AmodalJob> job =
        NewJob(k, info, bounds, planes, maps, gen, options.tile_size, avx512 || avx2);
    if (options.amodal_masks) stats.amodal_mask = MaskImage(job->bw, job->bh, 1, 0);
    // The frame's scene with the object's ray mask (only that instance
    // answers: the same hits as a scene of it alone, without building one per
    // object and frame); a one-instance scene past the mask bits.
    const unsigned ray_mask = AmodalRayMask(static_cast<int>(k));
    if (ray_mask == 1u) job->alone = MakeScene(infos, static_cast<int>(k));
    job->scene = job->alone.scene ? job->alone.scene : top;
    job->ray_mask = job->alone.scene ? 0xFFFFFFFFu : ray_mask;
    job->first_item = items;
    items += job->grid.count();
    jobs.push_back(std::move(job));
  }

  // Every tile of every box: trace its unknown pixels, fill in the known
  // hits, count.
  std::vector<TileCount> tile_counts(items);
  ParallelFor(tbb::blocked_range<int>(0, items), [&](const tbb::blocked_range<int>& r) {
    FlushDenormalsScope ftz;
    for (int item = r.begin(); item < r.end(); ++item) {
      const auto next = std::upper_bound(
          jobs.begin(), jobs.end(), item,
          [](int i, const std::unique_ptr<AmodalJob>& j) { return i < j->first_item; });
      AmodalJob& job = **(next - 1);
      const int t = item - job.first_item;
      const InstanceInfo& info = infos[job.k];
      const int num_parts = info.mesh->num_parts;
      ObjectStats& stats = frame->objects[job.k];
      int tx0, ty0, tx1, ty1;
      job.grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
      bool traced = false;
      if constexpr (N == 16) {
        if (avx512) {
          TraceAmodal16(job.scene, gen, job.grid, t, t + 1, job.cull, info,
                        num_parts ? info.mesh->parts.data() : nullptr, job.hits.data(), job.bx0,
                        job.by0, job.bw, job.ray_mask);
          traced = true;
        }
      }
      if constexpr (N == 8) {
        if (avx2) {
          TraceAmodal8(job.scene, gen, job.grid, t, t + 1, job.cull, info,
                       num_parts ? info.mesh->parts.data() : nullptr, job.hits.data(), job.bx0,
                       job.by0, job.bw, job.ray_mask);
          traced = true;
        }
      }
      if (!traced) TraceTilePortable<N>(job, t, info, maps, gen, packet_width == 1, &job.hits);
      const RowKernels kernels = avx512 ? RowKernels::kAvx512
                                 : avx2 ? RowKernels::kAvx2
                                        : RowKernels::kPortable;
      FillKnownHits(job, stats, num_parts, maps, tx0, ty0, tx1, ty1, kernels, &job.hits);
      uint8_t* mask = options.amodal_masks ? stats.amodal_mask.data.data() : nullptr;
      tile_counts[item] = CountTile(job, num_parts, tx0, ty0, tx1, ty1, kernels, mask);
    }
  });

  for (const std::unique_ptr<AmodalJob>& job : jobs) {
    SumTiles(*job, tile_counts, infos[job->k].mesh->num_parts, &frame->objects[job->k]);
  }
}

template void Raycaster::Impl::AmodalPass<4>(const std::vector<InstanceInfo>&, const Camera&,
                                             const RenderOptions&, RTCScene, Frame*) const;
template void Raycaster::Impl::AmodalPass<8>(const std::vector<InstanceInfo>&, const Camera&,
                                             const RenderOptions&, RTCScene, Frame*) const;
template void Raycaster::Impl::AmodalPass<16>(const std::vector<InstanceInfo>&, const Camera&,
                                              const RenderOptions&, RTCScene, Frame*) const;

}  // namespace rbpsim::renderer
