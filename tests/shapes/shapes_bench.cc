// Generation time per instance and category (not part of ctest):
//   build-shapes/tests/shapes/shapes_bench --benchmark_min_time=0.2
#include <benchmark/benchmark.h>

#include "shapes/deform.h"
#include "shapes/generate.h"
#include "shapes/gltf_io.h"

namespace rbpsim::shapes {
namespace {

void BM_Generate(benchmark::State& state) {
  const Category c = static_cast<Category>(state.range(0));
  GeneratorOptions options;
  options.target_triangles = static_cast<int>(state.range(1));
  uint64_t i = 0;
  size_t faces = 0;
  for (auto _ : state) {
    Rng rng = Rng::Derive(1, {i++});
    ShapeInstance inst = Generate(c, Family::kTrain, rng, options);
    faces = inst.mesh.NumFaces();
    benchmark::DoNotOptimize(inst.mesh.vertices.data());
  }
  state.SetLabel(std::string(CategoryName(c)) + " " + std::to_string(faces) + " tris");
}

void BM_DeformNonLinear(benchmark::State& state) {
  const Category c = static_cast<Category>(state.range(0));
  Rng rng(3);
  const ShapeInstance inst = Generate(c, Family::kTrain, rng);
  for (auto _ : state) {
    const DeformationRecord d = SampleDeformation(c, DeformMode::kNonLinear, {}, rng);
    benchmark::DoNotOptimize(Deform(inst, d).mesh.vertices.data());
  }
  state.SetLabel(std::string(CategoryName(c)));
}

void BM_EncodeGlb(benchmark::State& state) {
  Rng rng(3);
  const ShapeInstance inst = Generate(Category::kMug, Family::kTrain, rng);
  for (auto _ : state) benchmark::DoNotOptimize(EncodeGlb(inst).size());
}

BENCHMARK(BM_Generate)->ArgsProduct({{0, 1, 2, 3, 4, 5}, {10000}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Generate)->ArgsProduct({{0, 2}, {2000, 20000}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DeformNonLinear)->DenseRange(0, 5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodeGlb)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rbpsim::shapes

BENCHMARK_MAIN();
