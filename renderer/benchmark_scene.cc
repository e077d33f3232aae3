#include "renderer/benchmark_scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "core/cpu_time.h"
#include "core/error.h"
#include "renderer/primitive_meshes.h"

namespace rbpsim::renderer {
namespace {

// camera_from_world for an OpenCV camera at `eye` looking at `target`, world y up.
Pose LookAt(const Vec3d& eye, const Vec3d& target) {
  const Vec3d z = (target - eye).normalized();
  const Vec3d x = z.cross(Vec3d::UnitY()).normalized();
  const Vec3d y = z.cross(x);
  Pose camera_from_world;
  camera_from_world.R.row(0) = x;
  camera_from_world.R.row(1) = y;
  camera_from_world.R.row(2) = z;
  camera_from_world.t = -camera_from_world.R * eye;
  return camera_from_world;
}

// Samples of one figure: wall ms per call, and CPU ms summed over all threads
// (what the work costs in core-ms even when other processes load the machine
// and stretch the wall time).
struct Samples {
  std::vector<double> wall_ms;
  double cpu_ms = 0.0;
  int calls = 0;

  template <typename Fn>
  void Run(int n, Fn&& fn) {
    const double cpu_start = ProcessCpuMs();
    for (int i = 0; i < n; ++i) {
      const auto start = std::chrono::steady_clock::now();
      fn();
      wall_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count());
    }
    cpu_ms += ProcessCpuMs() - cpu_start;
    calls += n;
  }
  Timing Result() {
    Timing t;
    t.cpu_ms = cpu_ms / calls;
    std::nth_element(wall_ms.begin(), wall_ms.begin() + wall_ms.size() / 2, wall_ms.end());
    t.wall_ms = wall_ms[wall_ms.size() / 2];
    return t;
  }
};

// FNV-1a over raw bytes (Fowler, Noll, Vo).
struct Fnv1a {
  uint64_t h = 14695981039346656037ull;
  void Bytes(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  template <typename T>
  void Value(const T& v) {
    Bytes(&v, sizeof(v));
  }
  template <typename T>
  void Vector(const std::vector<T>& v) {
    Value(v.size());
    Bytes(v.data(), v.size() * sizeof(T));
  }
  template <typename T>
  void Img(const Image<T>& im) {
    Value(im.width);
    Value(im.height);
    Value(im.channels);
    Vector(im.data);
  }
  void Box(const PixelBox& b) {
    Value(b.x);
    Value(b.y);
    Value(b.w);
    Value(b.h);
  }
};

}  // namespace

uint64_t FrameDigest(const Frame& frame) {
  Fnv1a f;
  f.Img(frame.depth);
  f.Img(frame.instance_ids);
  f.Img(frame.category_ids);
  f.Img(frame.part_ids);
  f.Img(frame.nocs);
  f.Img(frame.normals);
  f.Img(frame.incidence);
  f.Value(frame.objects.size());
  for (const ObjectStats& s : frame.objects) {
    f.Value(s.instance_id);
    f.Value(s.px_count_all);
    f.Value(s.px_count_visib);
    f.Value(s.visib_fract);
    f.Box(s.bbox_obj);
    f.Box(s.bbox_visib);
    f.Img(s.amodal_mask);
    f.Box(s.amodal_box);
    f.Vector(s.part_px_all);
    f.Vector(s.part_px_visib);
  }
  return f.h;
}

BenchmarkScene MakeTableScene(Raycaster* raycaster, const std::vector<MeshId>& meshes,
                              const std::vector<double>& scales) {
  RBPSIM_CHECK_EQ(meshes.size(), scales.size());
  BenchmarkScene bench;
  bench.camera = Camera::Camera25();
  const Pose camera_from_world = LookAt(Vec3d(0.0, 0.6, -0.62), Vec3d(0.0, 0.0, 0.05));
  Vec3f lo, hi;
  for (size_t k = 0; k < meshes.size(); ++k) {
    raycaster->MeshBounds(meshes[k], &lo, &hi);
    // Two rows of three on the table, each turned about the world up axis,
    // resting on its lowest point.
    const int col = static_cast<int>(k % 3), row = static_cast<int>(k / 3) % 2;
    const Vec3d on_table(-0.28 + 0.28 * col, -scales[k] * lo.y(), -0.12 + 0.34 * row);
    Pose world_from_object;
    world_from_object.R = AxisAngle(Vec3d::UnitY(), 0.7 * static_cast<double>(k));
    world_from_object.t = on_table;
    ObjectInstance object;
    object.mesh = meshes[k];
    object.camera_from_object = camera_from_world * world_from_object;
    object.scale = scales[k];
    object.instance_id = static_cast<uint16_t>(k + 1);
    object.category_id = static_cast<uint16_t>(k + 1);
    bench.scene.objects.push_back(object);
    bench.object_triangles += raycaster->NumTriangles(meshes[k]);
  }
  bench.deform_mesh = meshes.empty() ? -1 : meshes.front();
  bench.scene.supports.push_back(SupportPrimitive::Plane(camera_from_world, 3.0, 3.0));
  return bench;
}

BenchmarkScene MakeBenchmarkScene(Raycaster* raycaster) {
  TriangleMesh bumpy = MakeBumpySphere(1.0, 0.06, 7, 100, 50);
  TriangleMesh tall = MakeUnitCylinder(100, 49);
  for (Vec3f& v : tall.vertices) v.y() *= 2.0f;  // a can/bottle-like aspect
  NormalizeToNocsFrame(&bumpy);
  NormalizeToNocsFrame(&tall);
  const MeshId a = raycaster->AddMesh(bumpy), b = raycaster->AddMesh(tall);
  return MakeTableScene(raycaster, {a, b, a, b, a, b}, {0.16, 0.18, 0.20, 0.16, 0.18, 0.20});
}

void RaycasterBenchmarkOptions::Check() const {
  if (repeats < 1 || warmup < 0) {
    ThrowInputError("benchmark: repeats must be >= 1 and warmup >= 0 (got {}, {})", repeats,
                    warmup);
  }
}

RaycasterBenchmarkResult RunRaycasterBenchmark(
    const RaycasterBenchmarkOptions& options,
    const std::function<BenchmarkScene(Raycaster*)>& make_scene) {
  options.Check();
  Raycaster raycaster;
  const BenchmarkScene bench = make_scene(&raycaster);
  RaycasterBenchmarkResult r;
  r.packet_width = raycaster.PacketWidth();
  r.description = raycaster.Description();
  r.rays = static_cast<int64_t>(bench.camera.width) * bench.camera.height;
  r.triangles = bench.object_triangles;
  const int64_t hits = raycaster.TraceBare(bench.scene, bench.camera);
  r.hit_rate = static_cast<double>(hits) / r.rays;

  const RenderOptions depth_only = RenderOptions::DepthOnly();
  const RenderOptions all;
  // Each figure is its own loop; frames reuse their buffers as a renderer
  // loop over a dataset would (RenderInto).
  Frame depth_frame, all_frame;
  // The three figures are measured in interleaved rounds so that a change of
  // machine load or clock hits all of them alike.
  auto bare = [&] { raycaster.TraceBare(bench.scene, bench.camera); };
  auto depth = [&] { raycaster.RenderInto(bench.scene, bench.camera, depth_only, &depth_frame); };
  auto full = [&] { raycaster.RenderInto(bench.scene, bench.camera, all, &all_frame); };
  for (int i = 0; i < options.warmup; ++i) {
    bare();
    depth();
    full();
  }
  Samples s_bare, s_depth, s_all;
  constexpr int kRounds = 5;
  for (int round = 0; round < kRounds; ++round) {
    const int n = std::max(1, options.repeats / kRounds);
    s_bare.Run(n, bare);
    s_depth.Run(n, depth);
    s_all.Run(n, full);
  }
  r.bare = s_bare.Result();
  r.depth = s_depth.Result();
  r.all = s_all.Result();
  r.depth_digest = FrameDigest(depth_frame);
  r.all_digest = FrameDigest(all_frame);
  for (const ObjectStats& s : all_frame.objects) {
    r.amodal_box_pixels += static_cast<int64_t>(s.amodal_box.w) * s.amodal_box.h;
  }

  // Rebuild cost of a deformed mesh: alternate two vertex sets so every
  // update really changes the geometry.
  std::vector<Vec3f> a = raycaster.MeshVertices(bench.deform_mesh), b = a;
  for (Vec3f& v : b) v = v.cwiseProduct(Vec3f(1.05f, 0.95f, 1.0f));
  int flip = 0;
  r.rebuild_triangles = raycaster.NumTriangles(bench.deform_mesh);
  Samples s_rebuild;
  s_rebuild.Run(options.repeats,
                [&] { raycaster.UpdateMeshVertices(bench.deform_mesh, (flip++ % 2) ? a : b); });
  r.rebuild = s_rebuild.Result();
  return r;
}

}  // namespace rbpsim::renderer
