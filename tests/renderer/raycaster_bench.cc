// Google Benchmark of the issue-3 frame (6 objects, ~60k triangles, 640x480,
// on a table): the bare rtcIntersect loop, depth only and all outputs, on the
// same scene in the same run, and the outputs added one at a time. Not part of ctest. Run:
//   build/tests/renderer/renderer_raycaster_bench --benchmark_counters_tabular=true
// Threads: RBPSIM_BENCH_THREADS (default 1, i.e. per core).

#include <benchmark/benchmark.h>

#include <cstdlib>

#include "core/log.h"
#include "renderer/benchmark_scene.h"
#include "renderer/primitive_meshes.h"

namespace rbpsim::renderer {
namespace {

int Threads() {
  const char* env = std::getenv("RBPSIM_BENCH_THREADS");
  return env ? std::atoi(env) : 1;
}

struct Fixture {
  Raycaster raycaster;
  BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
};

Fixture& Shared() {
  static Fixture fixture;
  return fixture;
}

void Report(benchmark::State& state) {
  const Fixture& f = Shared();
  const double rays = static_cast<double>(f.bench.camera.width) * f.bench.camera.height;
  state.counters["Mrays/s"] =
      benchmark::Counter(rays * state.iterations() / 1e6, benchmark::Counter::kIsRate);
  state.counters["threads"] = Threads();
}

void BM_BareIntersectLoop(benchmark::State& state) {
  ThreadLimit limit(Threads());
  Fixture& f = Shared();
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.raycaster.TraceBare(f.bench.scene, f.bench.camera));
  }
  Report(state);
}

void BM_RenderDepthOnly(benchmark::State& state) {
  ThreadLimit limit(Threads());
  Fixture& f = Shared();
  const RenderOptions options = RenderOptions::DepthOnly();
  Frame frame;
  for (auto _ : state) f.raycaster.RenderInto(f.bench.scene, f.bench.camera, options, &frame);
  Report(state);
}

void BM_RenderAllOutputs(benchmark::State& state) {
  ThreadLimit limit(Threads());
  Fixture& f = Shared();
  Frame frame;
  for (auto _ : state) f.raycaster.RenderInto(f.bench.scene, f.bench.camera, {}, &frame);
  Report(state);
}

// What each output costs: the outputs added one at a time to depth only
// (arg 0 = depth only ... 5 = all outputs with amodal masks).
void BM_RenderOutputsUpTo(benchmark::State& state) {
  ThreadLimit limit(Threads());
  Fixture& f = Shared();
  RenderOptions o = RenderOptions::DepthOnly();
  const int64_t level = state.range(0);
  o.labels = level >= 1;
  o.nocs = level >= 2;
  o.normals = level >= 3;
  o.object_stats = level >= 4;
  o.amodal_masks = level >= 5;
  static const char* kNames[] = {"depth",    "+labels", "+nocs",
                                 "+normals", "+stats",  "+amodal masks"};
  state.SetLabel(kNames[level]);
  Frame frame;
  for (auto _ : state) f.raycaster.RenderInto(f.bench.scene, f.bench.camera, o, &frame);
  Report(state);
}

void BM_UpdateMeshVertices(benchmark::State& state) {
  ThreadLimit limit(Threads());
  Raycaster raycaster;
  const BenchmarkScene bench = MakeBenchmarkScene(&raycaster);
  const size_t n = raycaster.NumTriangles(bench.deform_mesh);
  TriangleMesh base = MakeBumpySphere(1.0, 0.06, 7, 100, 50);
  std::vector<Vec3f> a = base.vertices, b = base.vertices;
  for (Vec3f& v : b) v *= 1.01f;
  int flip = 0;
  for (auto _ : state) raycaster.UpdateMeshVertices(bench.deform_mesh, (flip++ % 2) ? a : b);
  state.counters["triangles"] = static_cast<double>(n);
}

BENCHMARK(BM_BareIntersectLoop)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderDepthOnly)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderAllOutputs)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderOutputsUpTo)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_UpdateMeshVertices)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace rbpsim::renderer

BENCHMARK_MAIN();
