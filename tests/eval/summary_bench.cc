// Summary throughput (not a ctest): Summarize() over 100k records must take < 1 s.
//   cmake --build <build> --target eval_summary_bench && <build>/tests/eval/eval_summary_bench
#include <benchmark/benchmark.h>

#include "core/draw_vector.h"
#include "core/rng.h"
#include "eval/summary.h"

namespace rbpsim::eval {
namespace {

// Five objects per image, classes drawn at random. `dense`: the ground-truth boxes
// of one image overlap one another (a worst case: every same-class cross pair
// needs an exact IoU); otherwise they stand 0.4 m apart, as real objects do.
std::vector<Record> MakeRecords(int n, bool dense = false) {
  std::vector<Record> records;
  Rng rng(42);
  for (int k = 0; k < n; ++k) {
    Record r;
    r.suite = "bench";
    r.frame = k / 5;
    r.instance = k % 5 + 1;
    r.category = CategoryFromId(static_cast<int>(rng.UniformInt(0, 5)));
    r.handle_visible = rng.Bernoulli(0.5);
    if (dense) {
      const double y = rng.Uniform(-0.2, 0.2), x = rng.Uniform(-0.3, 0.3);  // one fixed order
      r.gt.camera_from_object.t = Vec3d(x, y, 1.0);
    } else {
      r.gt.camera_from_object.t = Vec3d(0.4 * (k % 5) - 0.8, rng.Uniform(-0.1, 0.1), 1.5);
    }
    r.gt.size = MeanSizeReal(r.category);
    r.factors["noise"] = std::to_string(k % 4);
    if (rng.Bernoulli(0.95)) {
      r.has_prediction = true;
      r.score = rng.Uniform();
      r.pred = r.gt;
      const double angle = std::abs(rng.Normal(0, 0.15));
      r.pred.camera_from_object.R =
          AxisAngle(DrawVector<3>([&] { return rng.Normal(); }).normalized(), angle);
      r.pred.camera_from_object.t += 0.02 * DrawVector<3>([&] { return rng.Normal(); });
      r.errors = ComputeErrors(r.pred, r.gt, r.category, r.handle_visible);
    }
    records.push_back(r);
  }
  return records;
}

void BM_Summarize(benchmark::State& state) {
  const std::vector<Record> records = MakeRecords(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(Summarize(records));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Summarize)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_SummarizeDense(benchmark::State& state) {
  const std::vector<Record> records = MakeRecords(static_cast<int>(state.range(0)), true);
  for (auto _ : state) benchmark::DoNotOptimize(Summarize(records));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SummarizeDense)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_SummarizeByFactor(benchmark::State& state) {
  const std::vector<Record> records = MakeRecords(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(SummarizeByFactor(records, "noise"));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SummarizeByFactor)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_ComputeErrors(benchmark::State& state) {
  const std::vector<Record> records = MakeRecords(1000);
  size_t k = 0;
  for (auto _ : state) {
    const Record& r = records[k++ % records.size()];
    benchmark::DoNotOptimize(ComputeErrors(r.pred, r.gt, r.category, r.handle_visible));
  }
}
BENCHMARK(BM_ComputeErrors);

}  // namespace
}  // namespace rbpsim::eval

BENCHMARK_MAIN();
