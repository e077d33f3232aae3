// `rbpsim bench` section "shapes": generation time per instance and .glb encoding.

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "app/bench.h"
#include "core/category.h"
#include "core/rng.h"
#include "shapes/generate.h"
#include "shapes/gltf_io.h"

namespace rbpsim::app {
namespace {

// Generation time per instance (train family, default ~10k triangles) for
// each category, and the .glb encoding time, on one thread (the generators
// are serial; `rbpsim shapes` runs them one after another). Medians over
// `repeats` instances, each from its own seed.
void ShapesSection(const BenchContext& context, BenchTable* table) {
  using Clock = std::chrono::steady_clock;
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const shapes::GeneratorOptions options;  // the default triangle target
  std::vector<double> encode_ms;
  size_t encode_bytes = 0;
  for (Category c : kAllCategories) {
    std::vector<double> generate_ms;
    size_t triangles = 0;
    for (int r = 0; r < context.repeats; ++r) {
      Rng rng = Rng::Derive(2022, {static_cast<uint64_t>(CategoryId(c)), static_cast<uint64_t>(r)});
      const auto t0 = Clock::now();
      const shapes::ShapeInstance inst = shapes::Generate(c, shapes::Family::kTrain, rng, options);
      const auto t1 = Clock::now();
      const std::string glb = shapes::EncodeGlb(inst);
      const auto t2 = Clock::now();
      generate_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      encode_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
      triangles = inst.mesh.NumFaces();
      encode_bytes = std::max(encode_bytes, glb.size());
    }
    table->Add("shapes", fmt::format("generate {}", CategoryName(c)), 1, median(generate_ms),
               "ms/inst",
               fmt::format("{} triangles (target {})", triangles, options.target_triangles));
  }
  table->Add("shapes", ".glb encode", 1, median(encode_ms), "ms/inst",
             fmt::format("median over all categories, up to {} kB", encode_bytes / 1024));
}

}  // namespace

void AddShapesBench(BenchSections* sections) {
  sections->push_back(
      {"shapes", "category generators (ms per instance) and .glb encoding", ShapesSection});
}

}  // namespace rbpsim::app
