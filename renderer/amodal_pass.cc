// The amodal pass of a frame (Raycaster::Impl::AmodalPass): each object
// rendered alone over its projected bbox in the enlarged image (BOP's
// px_count_all, bbox_obj, visib_fract, amodal mask, per-part counts). Most
// pixels are answered from the full frame; only the rest are traced, with a
// ray mask that only the object answers. The AVX-512 kernels
// (avx512_amodal.cc) pick, pack and count the same pixels as the portable
// code here.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "renderer/avx512_kernels.h"
#include "renderer/packet_tracing.h"
#include "renderer/portable_shading.h"
#include "renderer/raycaster_impl.h"
#include "renderer/screen_hull.h"

namespace rbpsim::renderer {

namespace {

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

}  // namespace

// Each object rendered alone over its projected bbox, in enlarged-image
// coordinates (BOP counts the truncated part too). Inside the image the full
// frame already answers most pixels: where the object is visible it is hit,
// and where the full-frame ray missed everything it cannot be hit. Only the
// remaining pixels (behind other geometry, or outside the image) are traced,
// with the object's ray mask (AmodalRayMask). The objects are set up one by
// one (cheap), then every tile of every box is traced, filled in and
// counted in one parallel loop (per-object loops left the second thread idle
// at each object's setup, counting and join), then each object's tiles are
// summed (integer sums: the same whatever the split).
template <int N>
void Raycaster::Impl::AmodalPass(const std::vector<InstanceInfo>& infos, const Camera& camera,
                                 const RenderOptions& options, RTCScene top,
                                 Frame* frame) const {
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
  const std::vector<SupportPlane> planes = SupportPlanes(infos);
  std::vector<std::unique_ptr<AmodalJob>> jobs;
  int items = 0;
  for (size_t k = 0; k < frame->objects.size(); ++k) {
    const InstanceInfo& info = infos[k];
    ObjectStats& stats = frame->objects[k];
    // Screen bbox of the 8 corners of the mesh bbox; a corner at or behind
    // the camera plane makes the projection unbounded: use the whole limit.
    int bx0 = lim_x0, by0 = lim_y0, bx1 = lim_x1, by1 = lim_y1;
    bool bounded = true;
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300, zmax = -1e300;
    std::vector<Vec2d> corners;
    std::vector<Vec3d> corners_3d;
    for (int c = 0; c < 8; ++c) {
      const Vec3f corner((c & 1) ? info.mesh->hi.x() : info.mesh->lo.x(),
                         (c & 2) ? info.mesh->hi.y() : info.mesh->lo.y(),
                         (c & 4) ? info.mesh->hi.z() : info.mesh->lo.z());
      const Vec3d p = (info.linear * corner + info.translation).cast<double>();
      corners_3d.push_back(p);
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
    auto job = std::make_unique<AmodalJob>();
    job->k = k;
    job->bx0 = bx0;
    job->by0 = by0;
    job->bw = bx1 - bx0;
    job->bh = by1 - by0;
    job->span_lo.resize(job->bh);
    job->span_hi.resize(job->bh);
    for (int j = 0; j < job->bh; ++j) {
      hull.RowSpan(by0 + j, bx0, bx1, &job->span_lo[j], &job->span_hi[j]);
    }
    job->hits.assign(static_cast<size_t>(job->bw) * job->bh, 0);
    if (options.amodal_masks) stats.amodal_mask = MaskImage(job->bw, job->bh, 1, 0);
    // The frame's scene with the object's ray mask (only that instance
    // answers: the same hits as a scene of it alone, without building one per
    // object and frame); a one-instance scene past the mask bits.
    const unsigned ray_mask = AmodalRayMask(static_cast<int>(k));
    if (ray_mask == 1u) job->alone = MakeScene(infos, static_cast<int>(k));
    job->scene = job->alone.scene ? job->alone.scene : top;
    job->ray_mask = job->alone.scene ? 0xFFFFFFFFu : ray_mask;
    // The AVX-512 pass reads the frame's depth and ids 16 pixels of a row at
    // a time: in tiles as wide as the box, it reads each image row front to
    // back (what the hardware prefetchers follow), and packs the lanes to
    // trace over the whole width (a ray's hit does not depend on the other
    // lanes of its packet, so the frame is the same).
    job->grid = TileGrid{bx0, by0, bx1, by1, options.tile_size, avx512 ? job->bw : 0};
    job->first_item = items;
    items += job->grid.count();
    AmodalCull& cull = job->cull;
    cull.w = w;
    cull.h = h;
    cull.depth = depth;
    cull.inst_map = inst_map;
    cull.id = info.instance_id;
    cull.z_beyond = z_beyond;
    cull.by0 = by0;
    cull.span_lo = job->span_lo.data();
    cull.span_hi = job->span_hi.data();
    cull.gen = &gen;
    cull.bounded = bounded;
    if (bounded) {
      AddPlanesInFront(planes, corners_3d, &cull);
      // The ray in mesh units: p_mesh = L^-1 (p_cam - t), L = R * scale.
      const Mat3d inv = info.linear.cast<double>().inverse();
      const Vec3d o = -(inv * info.translation.cast<double>());
      const Vec3d lo = info.mesh->lo.cast<double>(), hi = info.mesh->hi.cast<double>();
      const double margin = 1e-3 * (hi - lo).norm() + 1e-6;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) cull.m[a][b] = static_cast<float>(inv(a, b));
        cull.o[a] = static_cast<float>(o[a]);
        cull.lo[a] = static_cast<float>(lo[a] - margin);
        cull.hi[a] = static_cast<float>(hi[a] + margin);
      }
    }
    jobs.push_back(std::move(job));
  }

  std::vector<TileCount> tile_counts(items);
  tbb::parallel_for(tbb::blocked_range<int>(0, items), [&](const tbb::blocked_range<int>& r) {
    FlushDenormalsScope ftz;
    for (int item = r.begin(); item < r.end(); ++item) {
      const auto next = std::upper_bound(
          jobs.begin(), jobs.end(), item,
          [](int i, const std::unique_ptr<AmodalJob>& j) { return i < j->first_item; });
      AmodalJob& job = **(next - 1);
      const int t = item - job.first_item;
      const InstanceInfo& info = infos[job.k];
      const MeshRecord& mesh = *info.mesh;
      ObjectStats& stats = frame->objects[job.k];
      const AmodalCull& cull = job.cull;
      const uint16_t id = cull.id;
      int tx0, ty0, tx1, ty1;
      job.grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
      // Trace the tile's unknown pixels.
      if constexpr (N == 16) {
        if (avx512) {
          TraceAmodal16(job.scene, gen, job.grid, t, t + 1, cull, info,
                        mesh.num_parts ? mesh.parts.data() : nullptr, job.hits.data(), job.bx0,
                        job.by0, job.bw, job.ray_mask);
        }
      }
      if (N != 16 || !avx512) {
        auto in_image = [w, h](int u, int v) { return u >= 0 && v >= 0 && u < w && v < h; };
        // Where the full frame saw other geometry at depth z, the object
        // cannot be hit before z (the frame would have seen it), so the ray
        // starts just short of z: BVH nodes in front, i.e. most of an object
        // standing on the table, are culled at once. Negative = known
        // answer, not traced.
        auto want = [&](int u, int v) -> float {
          // The known answers first: they are cheaper than the hull test.
          if (!in_image(u, v)) return job.InHull(u, v) ? 0.0f : -1.0f;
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
            if (!valid[i]) continue;  // known answer, filled in below
            const int u = px + i % kW, v = py + i / kW;
            uint16_t label = 0;
            if (rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
              label = mesh.num_parts
                          ? mesh.parts[HitFace(info, rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i],
                                               rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.tfar[i])] +
                                1
                          : 1;
            }
            job.hits[static_cast<size_t>(v - job.by0) * job.bw + (u - job.bx0)] = label;
          }
        };
        TraceTiles<N>(job.scene, gen, job.grid, t, t + 1, want, on_packet, job.ray_mask,
                      packet_width == 1);
      }
      // The known hits: where the full frame sees the object (inside its
      // visible bbox); every other known pixel is a miss, as `hits` starts.
      if (!stats.bbox_visib.empty()) {
        const int vx0 = std::max(stats.bbox_visib.x, tx0);
        const int vx1 = std::min(stats.bbox_visib.x + stats.bbox_visib.w, tx1);
        const int vy0 = std::max(stats.bbox_visib.y, ty0);
        const int vy1 = std::min(stats.bbox_visib.y + stats.bbox_visib.h, ty1);
        for (int v = vy0; v < vy1 && vx0 < vx1; ++v) {
          const uint16_t* inst_row = inst_map + static_cast<size_t>(v) * w;
          const uint16_t* part_row = part_map ? part_map + static_cast<size_t>(v) * w : nullptr;
          uint16_t* hit_row = job.hits.data() + static_cast<size_t>(v - job.by0) * job.bw - job.bx0;
          if (avx512) {
            FillKnownHits16(inst_row, mesh.num_parts ? part_row : nullptr, hit_row, vx0, vx1, id);
            continue;
          }
          for (int u = vx0; u < vx1; ++u) {
            if (inst_row[u] == id) hit_row[u] = mesh.num_parts ? part_row[u] : 1;
          }
        }
      }
      // Counts over the tile, row by row; mask rows.
      TileCount& tc = tile_counts[item];
      tc.parts.assign(mesh.num_parts, 0);
      uint8_t* mask = options.amodal_masks ? stats.amodal_mask.data.data() : nullptr;
      const int c0 = tx0 - job.bx0, n = tx1 - tx0;
      for (int j = ty0 - job.by0; j < ty1 - job.by0; ++j) {
        const uint16_t* row = job.hits.data() + static_cast<size_t>(j) * job.bw + c0;
        uint8_t* mask_row = mask ? mask + static_cast<size_t>(j) * job.bw + c0 : nullptr;
        int row_count = 0, first = n, last = -1;
        if (avx512) {
          // Labels by compares for a few parts (the categories have 1-4), else one by one.
          const bool few_parts = mesh.num_parts <= 16;
          CountHitRow16(row, n, mask_row, few_parts ? mesh.num_parts : 0, tc.parts.data(),
                        &row_count, &first, &last);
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
            if (mesh.num_parts) ++tc.parts[row[i] - 1];
          }
        }
        tc.AddRow(j, row_count, c0 + first, c0 + last);
      }
    }
  });

  for (const std::unique_ptr<AmodalJob>& job : jobs) {
    ObjectStats& stats = frame->objects[job->k];
    TileCount total;
    total.parts.assign(infos[job->k].mesh->num_parts, 0);
    for (int item = job->first_item; item < job->first_item + job->grid.count(); ++item) {
      const TileCount& tc = tile_counts[item];
      total.count += tc.count;
      total.x0 = std::min(total.x0, tc.x0);
      total.y0 = std::min(total.y0, tc.y0);
      total.x1 = std::max(total.x1, tc.x1);
      total.y1 = std::max(total.y1, tc.y1);
      for (size_t p = 0; p < total.parts.size(); ++p) total.parts[p] += tc.parts[p];
    }
    stats.px_count_all = total.count;
    stats.part_px_all = total.parts;
    if (total.count > 0) {
      stats.bbox_obj = {job->bx0 + total.x0, job->by0 + total.y0, total.x1 - total.x0 + 1,
                        total.y1 - total.y0 + 1};
      stats.visib_fract =
          static_cast<double>(stats.px_count_visib) / static_cast<double>(stats.px_count_all);
    }
  }
}

template void Raycaster::Impl::AmodalPass<4>(const std::vector<InstanceInfo>&, const Camera&,
                                             const RenderOptions&, RTCScene, Frame*) const;
template void Raycaster::Impl::AmodalPass<8>(const std::vector<InstanceInfo>&, const Camera&,
                                             const RenderOptions&, RTCScene, Frame*) const;
template void Raycaster::Impl::AmodalPass<16>(const std::vector<InstanceInfo>&, const Camera&,
                                              const RenderOptions&, RTCScene, Frame*) const;

}  // namespace rbpsim::renderer
