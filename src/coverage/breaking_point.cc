#include "coverage/breaking_point.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

#include "core/error.h"
#include "core/rng.h"
#include "eval/summary.h"

namespace rbpsim::coverage {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The frames evaluated at one factor value, matched once per change.
struct ValueData {
  double value = 0.0;
  int batches = 0;
  std::vector<eval::Record> records;
  std::vector<eval::ImageMatches> images;
  std::unique_ptr<eval::ReportedApCalculator> calc;
  std::vector<int> all;  // 0..images-1

  void Add(std::vector<eval::Record> batch) {
    records.insert(records.end(), std::make_move_iterator(batch.begin()),
                   std::make_move_iterator(batch.end()));
    ++batches;
    images = eval::MatchImages(records);
    calc = std::make_unique<eval::ReportedApCalculator>(images);
    all.resize(images.size());
    std::iota(all.begin(), all.end(), 0);
  }
  double Metric(int k) { return (*calc)(all)[static_cast<size_t>(k)]; }
};

// Order statistics (nearest rank), so that infinite entries stay infinite.
double RankQuantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  return v[static_cast<size_t>(q < 0.5 ? std::floor(pos) : std::ceil(pos))];
}

// First crossing of `target` walking outward: t = harshness (|x - inside|),
// sorted ascending, m = metric; (0, base) is the start. kInf when none.
double Crossing(double base, double target, const std::vector<double>& t,
                const std::vector<double>& m) {
  double t_prev = 0.0, m_prev = base;
  if (m_prev <= target) return 0.0;
  for (size_t i = 0; i < t.size(); ++i) {
    if (m[i] <= target) return t_prev + (m_prev - target) / (m_prev - m[i]) * (t[i] - t_prev);
    t_prev = t[i];
    m_prev = m[i];
  }
  return kInf;
}

}  // namespace

void BreakingOptions::Check() const {
  ReportedMetricIndex(metric);
  if (!(drop > 0 && drop < 100))
    ThrowInputError("--drop must be in (0, 100) points (got {})", drop);
  if (batch < 1) ThrowInputError("--batch must be >= 1 (got {})", batch);
  if (baseline_batches < 1)
    ThrowInputError("baseline batches must be >= 1 (got {})", baseline_batches);
  if (max_frames < batch)
    ThrowInputError("--max-frames must be >= --batch (got {} < {})", max_frames, batch);
  if (bootstrap < 10) ThrowInputError("--bootstrap must be >= 10 (got {})", bootstrap);
  if (!(confidence > 0 && confidence < 1))
    ThrowInputError("--confidence must be in (0, 1) (got {})", confidence);
}

int ReportedMetricIndex(const std::string& name) {
  for (int k = 0; k < eval::kNumReported; ++k)
    if (name == eval::kReportedNames[static_cast<size_t>(k)]) return k;
  std::string names;
  for (const char* n : eval::kReportedNames) names += std::string(names.empty() ? "" : ", ") + n;
  ThrowInputError("--metric: unknown metric \"{}\" (expected one of {})", name, names);
}

BreakingPoint FindBreakingPoint(const BreakingAxis& axis, const BreakingOptions& options,
                                const BatchEvaluator& evaluate) {
  options.Check();
  if (!axis.categorical && (axis.end == axis.inside || !(axis.tolerance > 0)))
    ThrowInputError("breaking point {}: needs end != inside and tolerance > 0", axis.label);
  const int k = ReportedMetricIndex(options.metric);
  const double dir = axis.end >= axis.inside ? 1.0 : -1.0;
  auto harsh = [&](double x) { return dir * (x - axis.inside); };
  const double span = harsh(axis.end);

  BreakingPoint bp;
  bp.axis = axis;
  bp.metric = options.metric;
  bp.drop = options.drop;
  ValueData base;
  base.value = axis.inside;
  std::vector<std::unique_ptr<ValueData>> values;  // sorted by harshness
  auto add_batch = [&](ValueData& v) {
    v.Add(evaluate(v.value, v.batches));
    bp.frames += options.batch;
  };
  auto value_at = [&](double x) -> ValueData& {
    for (auto& v : values)
      if (std::fabs(v->value - x) < 1e-12) return *v;
    auto v = std::make_unique<ValueData>();
    v->value = x;
    ValueData& ref = *v;
    values.push_back(std::move(v));
    std::sort(values.begin(), values.end(),
              [&](const auto& a, const auto& b) { return harsh(a->value) < harsh(b->value); });
    return ref;
  };

  for (int b = 0; b < options.baseline_batches; ++b) add_batch(base);
  std::vector<double> grid = axis.categorical ? std::vector<double>{axis.end} : axis.grid;
  if (!axis.categorical && std::find(grid.begin(), grid.end(), axis.end) == grid.end())
    grid.push_back(axis.end);
  for (const double x : grid) {
    if (!axis.categorical && (harsh(x) <= 0 || harsh(x) > span))
      ThrowInputError("breaking point {}: grid value {} is not between inside {} and end {}",
                      axis.label, x, axis.inside, axis.end);
    add_batch(value_at(x));
  }

  const double tail = 0.5 * (1 - options.confidence);
  Rng rng = Rng::Derive(options.seed, {0xb4ea'0002});
  for (int round = 0;; ++round) {
    // Point estimates, then the bootstrap of every metric and of the crossing.
    const double m0 = base.Metric(k);
    std::vector<double> t, m;
    for (auto& v : values) {
      t.push_back(harsh(v->value));
      m.push_back(v->Metric(k));
    }
    const double target = m0 - options.drop;
    const double c = Crossing(m0, target, t, m);
    std::vector<double> boot_c, boot_base, boot_drop_end;
    std::vector<std::vector<double>> boot_m(values.size());
    std::vector<int> pick;
    auto resample = [&](ValueData& v) {
      const int n = static_cast<int>(v.images.size());
      pick.resize(static_cast<size_t>(n));
      for (int& p : pick) p = static_cast<int>(rng.UniformInt(0, n - 1));
      return (*v.calc)(pick)[static_cast<size_t>(k)];
    };
    for (int b = 0; b < options.bootstrap; ++b) {
      const double bm0 = resample(base);
      std::vector<double> bm;
      for (size_t i = 0; i < values.size(); ++i) {
        bm.push_back(resample(*values[i]));
        boot_m[i].push_back(bm.back());
      }
      boot_base.push_back(bm0);
      boot_c.push_back(Crossing(bm0, bm0 - options.drop, t, bm));
      boot_drop_end.push_back(bm0 - bm.back());
    }
    bp.baseline = {
        axis.inside, base.batches * options.batch,  static_cast<int>(base.records.size()),
        m0,          RankQuantile(boot_base, tail), RankQuantile(boot_base, 1 - tail)};
    bp.points.clear();
    for (size_t i = 0; i < values.size(); ++i)
      bp.points.push_back({values[i]->value, values[i]->batches * options.batch,
                           static_cast<int>(values[i]->records.size()), m[i],
                           RankQuantile(boot_m[i], tail), RankQuantile(boot_m[i], 1 - tail)});
    bp.target = target;
    bp.found = std::isfinite(c);
    const double c_lo = RankQuantile(boot_c, tail), c_hi = RankQuantile(boot_c, 1 - tail);
    // Back to x units (dir < 0 swaps the ends).
    auto to_x = [&](double h) { return std::isfinite(h) ? axis.inside + dir * h : dir * kInf; };
    bp.estimate = bp.found ? to_x(c) : to_x(kInf);
    bp.lo = dir > 0 ? to_x(c_lo) : to_x(c_hi);
    bp.hi = dir > 0 ? to_x(c_hi) : to_x(c_lo);
    bp.drop_at_end = m0 - m.back();
    bp.drop_at_end_lo = RankQuantile(boot_drop_end, tail);
    bp.drop_at_end_hi = RankQuantile(boot_drop_end, 1 - tail);
    bp.rounds.push_back({bp.frames, bp.estimate, bp.lo, bp.hi, bp.found});

    // The bracket of the estimate: t[bi - 1] (or the baseline) < c <= t[bi].
    size_t bi = 0;
    while (bi < t.size() && t[bi] < c) ++bi;
    bi = std::min(bi, t.size() - 1);
    const double t_lo = bi == 0 ? 0.0 : t[bi - 1];
    // Stopping rules (header comment), then where to add frames. The bracket must
    // be within tolerance too: across a wide one the bootstrap only sees the
    // spread of a straight line between two far values, not the curve between.
    if (axis.categorical) {
      if (bp.drop_at_end_lo > options.drop || bp.drop_at_end_hi < options.drop) {
        bp.stop = "interval of the drop excludes the threshold";
        break;
      }
    } else if (bp.found && std::isfinite(c_hi) && c_hi - c_lo <= axis.tolerance &&
               t[bi] - t_lo <= axis.tolerance) {
      bp.stop = "interval within tolerance";
      break;
    }
    if (bp.frames + options.batch > options.max_frames) {
      bp.stop = "frame budget";
      break;
    }
    // Filled by push_back: GCC 12 warns (-Wnonnull, a false positive inside
    // std::copy) on assigning a braced list of pointers here.
    std::vector<ValueData*> grow;
    if (axis.categorical) {
      grow.push_back(&base);
      grow.push_back(values.back().get());
    } else if (!bp.found) {
      if (bp.points.back().lo > target) {
        bp.stop = "no crossing up to end";
        break;
      }
      grow.push_back(values.back().get());
    } else {
      const size_t i = bi;  // t[i] >= c: the bracket's harsh end
      grow.push_back(values[i].get());
      if (i > 0) grow.push_back(values[i - 1].get());
      if (t[i] - t_lo > 0.5 * axis.tolerance) {
        // A new value at the estimate, on a grid of tolerance / 10 so that
        // estimates that wander a little reuse it.
        const double step = axis.tolerance / 10;
        const double h = std::clamp(std::round(c / step) * step, t_lo + step, t[i] - step);
        // Evaluated first: the value nearest the crossing tells the most.
        if (h > t_lo && h < t[i]) grow.insert(grow.begin(), &value_at(axis.inside + dir * h));
      }
    }
    int most = 0;
    for (ValueData* v : grow) most = std::max(most, v->batches);
    if (!axis.categorical && base.batches < most) grow.push_back(&base);
    for (ValueData* v : grow) {
      if (bp.frames + options.batch > options.max_frames) break;
      add_batch(*v);
    }
    // A new value the budget left unevaluated has no frames: drop it.
    values.erase(
        std::remove_if(values.begin(), values.end(), [](const auto& v) { return v->batches == 0; }),
        values.end());
  }
  return bp;
}

}  // namespace rbpsim::coverage
