// `rbpsim bench` section "renderer": the bare Embree packet loop, depth only
// and all outputs on the issue-3 frame, in one run.

#include <fmt/format.h>

#include <string>
#include <vector>

#include "app/bench.h"
#include "core/log.h"
#include "renderer/benchmark_scene.h"

#ifdef RBPSIM_HAVE_SHAPES
#include "core/category.h"
#include "core/rng.h"
#include "shapes/generate.h"
#endif

namespace rbpsim::app {
namespace {

// The issue-3 frame: 6 objects on a table at 640x480. With the shapes module
// they are the 6 category generators' instances (~10k triangles each, part
// labels on); without it, procedural bumpy spheres and cylinders.
renderer::BenchmarkScene MakeRendererBenchScene(renderer::Raycaster* raycaster) {
#ifdef RBPSIM_HAVE_SHAPES
  std::vector<renderer::MeshId> meshes;
  std::vector<double> scales;
  for (Category c : kAllCategories) {
    Rng rng = Rng::Derive(2022, {static_cast<uint64_t>(CategoryId(c))});
    const shapes::ShapeInstance shape = shapes::Generate(c, shapes::Family::kTrain, rng);
    const std::vector<uint16_t> parts(shape.face_part.begin(), shape.face_part.end());
    meshes.push_back(raycaster->AddMesh(shape.mesh, parts));
    scales.push_back(shape.scale);
  }
  return renderer::MakeTableScene(raycaster, meshes, scales);
#else
  return renderer::MakeBenchmarkScene(raycaster);
#endif
}

// Bare Embree packet loop vs depth only vs all outputs, same scene, same run.
void RendererSection(const BenchContext& context, BenchTable* table) {
  std::vector<int> thread_counts = {1};
  if (context.threads != 1) thread_counts.push_back(context.threads);
  renderer::RaycasterBenchmarkOptions options;
  options.repeats = context.repeats;
  for (int threads : thread_counts) {
    ThreadLimit limit(threads);
    const int n = limit.threads();
    const renderer::RaycasterBenchmarkResult r =
        renderer::RunRaycasterBenchmark(options, MakeRendererBenchScene);
    const std::string scene = fmt::format("{}x{} rays, {} tris, hit {:.1f}%, {}", 640, 480,
                                          r.triangles, 100.0 * r.hit_rate, r.description);
    auto rows = [&](const std::string& figure, const renderer::Timing& t, const std::string& note) {
      table->Add("renderer", figure, n, t.wall_ms, "ms/frame", note);
      table->Add("renderer", figure, n, r.Mrays(t.wall_ms), "Mrays/s",
                 fmt::format("{:.1f} Mrays/s per thread; {:.1f} per core-s of CPU ({:.2f} cpu-ms)",
                             r.Mrays(t.wall_ms) / n, r.Mrays(t.cpu_ms), t.cpu_ms));
    };
    rows("bare rtcIntersect loop", r.bare, scene);
    rows("depth only", r.depth,
         fmt::format("{:.2f} x bare throughput (cpu {:.2f} x); frame digest {:016x}",
                     r.bare.wall_ms / r.depth.wall_ms, r.bare.cpu_ms / r.depth.cpu_ms,
                     r.depth_digest));
    rows("all outputs", r.all,
         fmt::format(
             "{:.2f} x bare throughput (cpu {:.2f} x); amodal boxes {} px; frame digest {:016x}",
             r.bare.wall_ms / r.all.wall_ms, r.bare.cpu_ms / r.all.cpu_ms, r.amodal_box_pixels,
             r.all_digest));
    table->Add("renderer", "mesh vertex update", n, r.rebuild.wall_ms, "ms",
               fmt::format("rebuild BVH of {} tris ({:.2f} cpu-ms)", r.rebuild_triangles,
                           r.rebuild.cpu_ms));
  }
}

}  // namespace

void AddRendererBench(BenchSections* sections) {
  sections->push_back(
      {"renderer", "Embree frame: bare loop, depth only, all outputs", RendererSection});
}

}  // namespace rbpsim::app
