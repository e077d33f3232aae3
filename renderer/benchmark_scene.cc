#include "renderer/benchmark_scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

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

template <typename Fn>
double MedianMs(int warmup, int repeats, Fn&& fn) {
  for (int i = 0; i < warmup; ++i) fn();
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

BenchmarkScene MakeBenchmarkScene(Raycaster* raycaster) {
  BenchmarkScene bench;
  bench.camera = Camera::Camera25();
  const Pose camera_from_world = LookAt(Vec3d(0.0, 0.55, -0.55), Vec3d(0.0, 0.0, 0.0));

  TriangleMesh bumpy = MakeBumpySphere(1.0, 0.06, 7, 100, 50);
  TriangleMesh tall = MakeUnitCylinder(100, 49);
  for (Vec3f& v : tall.vertices) v.y() *= 2.0f;  // a can/bottle-like aspect
  NormalizeToNocsFrame(&bumpy);
  NormalizeToNocsFrame(&tall);
  const MeshId meshes[2] = {raycaster->AddMesh(bumpy), raycaster->AddMesh(tall)};
  bench.deform_mesh = meshes[0];
  Vec3f lo, hi;
  for (int k = 0; k < 6; ++k) {
    const MeshId mesh = meshes[k % 2];
    const TriangleMesh& m = k % 2 ? tall : bumpy;
    m.Bounds(&lo, &hi);
    const double scale = 0.16 + 0.02 * (k % 3);
    // Two rows of three on the table, each turned about the world up axis.
    const Vec3d on_table(-0.2 + 0.2 * (k % 3), -scale * lo.y(), -0.08 + 0.18 * (k / 3));
    Pose world_from_object;
    world_from_object.R = AxisAngle(Vec3d::UnitY(), 0.7 * k);
    world_from_object.t = on_table;
    ObjectInstance object;
    object.mesh = mesh;
    object.camera_from_object = camera_from_world * world_from_object;
    object.scale = scale;
    object.instance_id = static_cast<uint16_t>(k + 1);
    object.category_id = static_cast<uint16_t>(k % 2 + 1);
    bench.scene.objects.push_back(object);
    bench.object_triangles += raycaster->NumTriangles(mesh);
  }
  bench.scene.supports.push_back(SupportPrimitive::Plane(camera_from_world, 3.0, 3.0));
  return bench;
}

void RaycasterBenchmarkOptions::Check() const {
  if (repeats < 1 || warmup < 0) {
    ThrowInputError("benchmark: repeats must be >= 1 and warmup >= 0 (got {}, {})", repeats,
                    warmup);
  }
}

RaycasterBenchmarkResult RunRaycasterBenchmark(const RaycasterBenchmarkOptions& options) {
  options.Check();
  Raycaster raycaster;
  const BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
  RaycasterBenchmarkResult r;
  r.packet_width = raycaster.PacketWidth();
  r.rays = static_cast<int64_t>(bench.camera.width) * bench.camera.height;
  r.triangles = bench.object_triangles;
  const int64_t hits = raycaster.TraceBare(bench.scene, bench.camera);
  r.hit_rate = static_cast<double>(hits) / r.rays;

  const RenderOptions depth_only = RenderOptions::DepthOnly();
  const RenderOptions all;
  // Each figure is its own loop; frames reuse their buffers as a renderer
  // loop over a dataset would (RenderInto).
  Frame depth_frame, all_frame;
  r.bare_ms = MedianMs(options.warmup, options.repeats,
                       [&] { raycaster.TraceBare(bench.scene, bench.camera); });
  r.depth_ms = MedianMs(options.warmup, options.repeats, [&] {
    raycaster.RenderInto(bench.scene, bench.camera, depth_only, &depth_frame);
  });
  r.all_ms = MedianMs(options.warmup, options.repeats, [&] {
    raycaster.RenderInto(bench.scene, bench.camera, all, &all_frame);
  });
  for (const ObjectStats& s : all_frame.objects) {
    r.amodal_box_pixels += static_cast<int64_t>(s.amodal_box.w) * s.amodal_box.h;
  }

  // Rebuild cost of a deformed mesh: alternate two vertex sets so every
  // update really changes the geometry.
  TriangleMesh base = MakeBumpySphere(1.0, 0.06, 7, 100, 50);
  NormalizeToNocsFrame(&base);
  std::vector<Vec3f> a = base.vertices, b = base.vertices;
  for (Vec3f& v : b) v = v.cwiseProduct(Vec3f(1.05f, 0.95f, 1.0f));
  int flip = 0;
  r.rebuild_triangles = raycaster.NumTriangles(bench.deform_mesh);
  r.rebuild_ms = MedianMs(options.warmup, options.repeats, [&] {
    raycaster.UpdateMeshVertices(bench.deform_mesh, (flip++ % 2) ? a : b);
  });
  return r;
}

}  // namespace rbpsim::renderer
