#include "coverage/shape_coverage.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"
#include "core/parallel.h"
#include "scene/sampler.h"
#include "shapes/generate.h"

namespace rbpsim::coverage {
namespace {

constexpr double kDeg = M_PI / 180.0;
// Queries added per direction between two checks against the best CD so far.
constexpr int kChunk = 64;

}  // namespace

void SamplingOptions::Check() const {
  if (dense_points < 1) ThrowInputError("dense surface points must be >= 1 (got {})", dense_points);
  if (query_points < 1 || query_points > dense_points)
    ThrowInputError("query points must be in [1, {}] (got {})", dense_points, query_points);
  if (screen_points < 1 || screen_points > query_points)
    ThrowInputError("screen points must be in [1, {}] (got {})", query_points, screen_points);
  if (floor_shapes < 0) ThrowInputError("floor shapes must be >= 0 (got {})", floor_shapes);
  for (size_t i = 0; i < prefixes.size(); ++i) {
    if (prefixes[i] < 1 || (i > 0 && prefixes[i] <= prefixes[i - 1]))
      ThrowInputError("reference prefixes must be increasing and >= 1");
  }
}

shapes::ShapeInstance MakeShape(const ShapeDistribution& d, Category category, uint64_t seed,
                                uint64_t stream, int j) {
  const uint64_t c = static_cast<uint64_t>(CategoryId(category));
  const uint64_t jj = static_cast<uint64_t>(j);
  std::vector<const shapes::ShapeInstance*> own;
  for (const shapes::ShapeInstance& m : d.meshes)
    if (m.category == category) own.push_back(&m);
  shapes::ShapeInstance shape;
  if (!own.empty()) {
    shape = *own[static_cast<size_t>(j) % own.size()];
  } else {
    Rng rng = Rng::Derive(seed, {stream, c, jj});
    shapes::GeneratorOptions generator;
    generator.target_triangles = d.triangles;
    shape = shapes::Generate(category, d.family, rng, generator);
  }
  Rng deform = Rng::Derive(seed, {stream, c, jj, kDeformKey});
  std::optional<scene::Range> lid;
  if (d.lid_angle_deg) lid = scene::Range{d.lid_angle_deg->first, d.lid_angle_deg->second};
  return scene::DeformLikeCell(std::move(shape), category, d.deform, d.deform_options,
                               lid ? &*lid : nullptr, deform);
}

std::vector<ShapeSample> DrawShapes(const ShapeDistribution& d, Category category, uint64_t seed,
                                    uint64_t stream, int count, const SamplingOptions& options,
                                    uint64_t surface_key) {
  std::vector<std::optional<ShapeSample>> slots(static_cast<size_t>(count));
  ParallelFor(0, count, [&](int j) {
    const shapes::ShapeInstance shape = MakeShape(d, category, seed, stream, j);
    Rng surface = Rng::Derive(seed, {stream, static_cast<uint64_t>(CategoryId(category)),
                                     static_cast<uint64_t>(j), surface_key});
    Vec3f lo, hi;
    shape.mesh.Bounds(&lo, &hi);
    const double opening = shape.articulation.valid ? shape.articulation.opening_angle / kDeg
                                                    : std::numeric_limits<double>::quiet_NaN();
    slots[static_cast<size_t>(j)] =
        ShapeSample{PointSet(SampleSurface(shape.mesh, options.dense_points, surface)),
                    (hi - lo).cast<double>(), opening};
  });
  std::vector<ShapeSample> out;
  out.reserve(slots.size());
  for (auto& s : slots) out.push_back(std::move(*s));
  return out;
}

double BoxRatio(const Vec3d& a, const Vec3d& b) {
  double r = 1.0;
  for (int i = 0; i < 3; ++i) {
    RBPSIM_CHECK_GT(a[i], 0.0);
    RBPSIM_CHECK_GT(b[i], 0.0);
    r = std::max({r, a[i] / b[i], b[i] / a[i]});
  }
  return r;
}

namespace {

// Running CD of one candidate: sums over the first `done` queries each way.
struct Partial {
  int ref = 0;
  int done = 0;
  double sum_test = 0.0;  // test queries against the reference's tree
  double sum_ref = 0.0;   // reference queries against the test's tree
};

double Value(const Partial& p, int nt, int nr) { return 0.5 * (p.sum_test / nt + p.sum_ref / nr); }

}  // namespace

Nearest NearestByChamfer(const ShapeSample& test, const std::vector<ShapeSample>& refs,
                         const SamplingOptions& options) {
  RBPSIM_CHECK(!refs.empty());
  const int nt = std::min(options.query_points, test.points.size());
  std::vector<int> prefixes = options.prefixes;
  if (prefixes.empty() || prefixes.back() != static_cast<int>(refs.size()))
    prefixes.push_back(static_cast<int>(refs.size()));
  Nearest best;
  best.chamfer = std::numeric_limits<double>::infinity();
  int begin = 0;
  for (const int end : prefixes) {
    RBPSIM_CHECK_LE(end, static_cast<int>(refs.size()));
    // Screen the block: a partial sum is a lower bound of the candidate's CD.
    std::vector<Partial> block;
    for (int r = begin; r < end; ++r) {
      const ShapeSample& ref = refs[static_cast<size_t>(r)];
      const int nr = std::min(options.query_points, ref.points.size());
      const int s = std::min({options.screen_points, nt, nr});
      block.push_back({r, s, ref.points.SumNearest(test.points.points(), 0, s),
                       test.points.SumNearest(ref.points.points(), 0, s)});
    }
    std::vector<double> bound(block.size());
    for (size_t i = 0; i < block.size(); ++i) {
      const int nr = std::min(options.query_points, refs[block[i].ref].points.size());
      bound[i] = Value(block[i], nt, nr);
    }
    std::vector<size_t> order(block.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return bound[a] < bound[b]; });
    for (const size_t i : order) {
      if (bound[i] >= best.chamfer) break;  // sorted: no later candidate can win
      Partial& p = block[i];
      const ShapeSample& ref = refs[static_cast<size_t>(p.ref)];
      const int nr = std::min(options.query_points, ref.points.size());
      bool abandoned = false;
      while (p.done < std::max(nt, nr)) {
        const int next = p.done + kChunk;
        if (p.done < nt)
          p.sum_test += ref.points.SumNearest(test.points.points(), p.done, std::min(next, nt));
        if (p.done < nr)
          p.sum_ref += test.points.SumNearest(ref.points.points(), p.done, std::min(next, nr));
        p.done = next;
        if (Value(p, nt, nr) >= best.chamfer) {
          abandoned = true;
          break;
        }
      }
      if (!abandoned) {
        best.chamfer = Value(p, nt, nr);
        best.index = p.ref;
      }
    }
    best.best_at_prefix.push_back(best.chamfer);
    begin = end;
  }
  return best;
}

CategoryCoverage CompareShapes(Category category, const std::vector<ShapeSample>& refs,
                               const std::vector<ShapeSample>& tests,
                               const std::vector<ShapeSample>& floor_samples,
                               const SamplingOptions& options) {
  RBPSIM_CHECK(!refs.empty());
  RBPSIM_CHECK_LE(floor_samples.size(), tests.size());
  CategoryCoverage out;
  out.category = category;
  out.references = static_cast<int>(refs.size());
  const size_t n = tests.size();
  std::vector<Nearest> nearest(n);
  ParallelFor(size_t{0}, n,
              [&](size_t i) { nearest[i] = NearestByChamfer(tests[i], refs, options); });
  out.prefixes = options.prefixes;
  if (out.prefixes.empty() || out.prefixes.back() != out.references)
    out.prefixes.push_back(out.references);
  out.mmd_at_prefix.assign(out.prefixes.size(), 0.0);
  for (size_t i = 0; i < n; ++i) {
    out.chamfer.push_back(nearest[i].chamfer);
    out.nearest.push_back(nearest[i].index);
    for (size_t k = 0; k < out.prefixes.size(); ++k)
      out.mmd_at_prefix[k] += nearest[i].best_at_prefix[k] / static_cast<double>(n);
    double ratio = std::numeric_limits<double>::infinity();
    double gap = std::numeric_limits<double>::infinity();
    for (const ShapeSample& r : refs) {
      ratio = std::min(ratio, BoxRatio(tests[i].extents, r.extents));
      if (std::isfinite(tests[i].opening_deg) && std::isfinite(r.opening_deg))
        gap = std::min(gap, std::fabs(tests[i].opening_deg - r.opening_deg));
    }
    out.box_ratio.push_back(ratio);
    if (std::isfinite(gap)) out.lid_gap_deg.push_back(gap);
  }
  double floor = 0.0;
  for (size_t i = 0; i < floor_samples.size(); ++i)
    floor += Chamfer(tests[i].points, floor_samples[i].points, options.query_points);
  out.sampling_floor =
      floor_samples.empty() ? 0.0 : floor / static_cast<double>(floor_samples.size());
  return out;
}

std::vector<double> ShareWithin(const std::vector<double>& values,
                                const std::vector<double>& thresholds) {
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  std::vector<double> out;
  for (const double t : thresholds) {
    const auto k = std::upper_bound(sorted.begin(), sorted.end(), t) - sorted.begin();
    out.push_back(sorted.empty() ? 0.0
                                 : static_cast<double>(k) / static_cast<double>(sorted.size()));
  }
  return out;
}

}  // namespace rbpsim::coverage
