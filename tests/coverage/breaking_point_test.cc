#include "coverage/breaking_point.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/error.h"
#include "core/rng.h"
#include "eval/summary.h"

namespace rbpsim::coverage {
namespace {

constexpr int kObjects = 4;  // per frame

// Frames whose objects pass 10deg5cm with probability p(x): a pass is a perfect
// prediction (score 1), a failure is turned by 30 degrees (score 0.5), so the
// 10deg5cm AP is exactly 100 x the share of passing objects. The pass draw
// u ~ U(0, 1) depends on (batch, frame, object) only: common random numbers.
std::vector<eval::Record> Frames(double x, int batch, int frames,
                                 const std::function<double(double)>& p) {
  std::vector<eval::Record> out;
  for (int f = 0; f < frames; ++f) {
    for (int i = 0; i < kObjects; ++i) {
      Rng rng = Rng::Derive(
          99, {static_cast<uint64_t>(batch), static_cast<uint64_t>(f), static_cast<uint64_t>(i)});
      eval::Record r;
      r.suite = "synthetic#" + std::to_string(batch) + "@" + std::to_string(x);
      r.frame = f;
      r.instance = i + 1;
      r.category = Category::kBottle;
      r.gt.camera_from_object = Pose::FromRt(Mat3d::Identity(), Vec3d(0.3 * i - 0.45, 0.0, 0.8));
      r.gt.size = Vec3d(0.08, 0.2, 0.08);
      r.has_prediction = true;
      r.pred = r.gt;
      const bool pass = rng.Uniform() < p(x);
      r.score = pass ? 1.0 : 0.5;
      if (!pass) r.pred.camera_from_object.R = AxisAngle(Vec3d::UnitX(), 30 * M_PI / 180);
      r.errors = eval::ComputeErrors(r.pred, r.gt, r.category, true);
      out.push_back(r);
    }
  }
  return out;
}

BreakingOptions Options() {
  BreakingOptions o;
  o.batch = 16;
  o.baseline_batches = 2;
  o.max_frames = 4000;
  o.bootstrap = 200;
  return o;
}

TEST(FindBreakingPoint, MetricIsThePassShareOfTheSyntheticFrames) {
  const auto p = [](double) { return 0.75; };
  const std::vector<eval::Record> r = Frames(0, 0, 64, p);
  int passes = 0;
  for (const auto& rec : r) passes += rec.errors.rotation_deg <= 10;
  const eval::Summary s = eval::Summarize(r);
  EXPECT_NEAR(s.mean.deg10_cm5, 100.0 * passes / r.size(), 1e-9);
}

TEST(FindBreakingPoint, FindsALinearFallsCrossingAndStopsWhenTight) {
  // 80 % inside, 10 points lost per unit: the 10-point drop is at x = 1.
  const auto p = [](double x) { return 0.8 - 0.1 * x; };
  BreakingAxis axis;
  axis.name = axis.label = "noise_level";
  axis.inside = 0;
  axis.end = 5;
  axis.grid = {2, 4};
  axis.tolerance = 0.8;
  int calls = 0;
  const BreakingOptions o = Options();
  const BreakingPoint bp = FindBreakingPoint(axis, o, [&](double x, int b) {
    ++calls;
    return Frames(x, b, o.batch, p);
  });
  EXPECT_TRUE(bp.found);
  EXPECT_EQ(bp.stop, "interval within tolerance");
  EXPECT_LE(bp.hi - bp.lo, axis.tolerance);
  EXPECT_LE(bp.lo, bp.estimate);
  EXPECT_GE(bp.hi, bp.estimate);
  EXPECT_NEAR(bp.estimate, 1.0, 0.5);
  EXPECT_NEAR(bp.baseline.metric, 80, 3 * std::sqrt(0.8 * 0.2 / bp.baseline.objects) * 100);
  EXPECT_DOUBLE_EQ(bp.target, bp.baseline.metric - 10);
  EXPECT_EQ(bp.frames, calls * o.batch);
  EXPECT_GT(bp.rounds.size(), 1u);  // it had to add frames
  // The search added a value near the crossing.
  bool near = false;
  for (const auto& q : bp.points) near |= std::fabs(q.value - 1.0) < 0.6;
  EXPECT_TRUE(near);
  // Deterministic.
  const BreakingPoint again =
      FindBreakingPoint(axis, o, [&](double x, int b) { return Frames(x, b, o.batch, p); });
  EXPECT_EQ(again.estimate, bp.estimate);
  EXPECT_EQ(again.frames, bp.frames);
}

TEST(FindBreakingPoint, SearchesDownwardAxes) {
  // visib-like: inside 0.8, harsher downward; 90 % at 0.8 falling 50 points per unit: crossing at
  // 0.6.
  const auto p = [](double v) { return std::clamp(0.9 - 0.5 * (0.8 - v), 0.0, 1.0); };
  BreakingAxis axis;
  axis.name = axis.label = "occlusion";
  axis.inside = 0.8;
  axis.end = 0.1;
  axis.grid = {0.4};
  axis.tolerance = 0.15;
  const BreakingOptions o = Options();
  const BreakingPoint bp =
      FindBreakingPoint(axis, o, [&](double x, int b) { return Frames(x, b, o.batch, p); });
  ASSERT_TRUE(bp.found);
  EXPECT_NEAR(bp.estimate, 0.6, 0.1);
  EXPECT_LT(bp.lo, bp.hi);
  EXPECT_LE(bp.lo, bp.estimate);
}

TEST(FindBreakingPoint, NoFallStopsWithNoCrossing) {
  const auto p = [](double) { return 0.9; };
  BreakingAxis axis;
  axis.name = axis.label = "mask_error";
  axis.inside = 1;
  axis.end = 8;
  axis.grid = {2, 4};
  const BreakingOptions o = Options();
  const BreakingPoint bp =
      FindBreakingPoint(axis, o, [&](double x, int b) { return Frames(x, b, o.batch, p); });
  EXPECT_FALSE(bp.found);
  EXPECT_EQ(bp.stop, "no crossing up to end");
  EXPECT_TRUE(std::isinf(bp.estimate));
  EXPECT_NEAR(bp.drop_at_end, 0.0, 10.0);  // no fall: only sampling noise
}

TEST(FindBreakingPoint, FrameBudgetStopsTheSearch) {
  const auto p = [](double x) { return 0.8 - 0.1 * x; };
  BreakingAxis axis;
  axis.name = axis.label = "noise_level";
  axis.inside = 0;
  axis.end = 5;
  axis.tolerance = 0.01;  // unreachable
  BreakingOptions o = Options();
  o.max_frames = 160;
  const BreakingPoint bp =
      FindBreakingPoint(axis, o, [&](double x, int b) { return Frames(x, b, o.batch, p); });
  EXPECT_EQ(bp.stop, "frame budget");
  EXPECT_LE(bp.frames, o.max_frames);
}

TEST(FindBreakingPoint, CategoricalAxisReportsTheDrop) {
  const auto p = [](double x) { return x < 0.5 ? 0.8 : 0.4; };
  BreakingAxis axis;
  axis.name = axis.label = "family";
  axis.categorical = true;
  axis.inside = 0;
  axis.end = 1;
  axis.inside_label = "train";
  axis.end_label = "heldout";
  const BreakingOptions o = Options();
  const BreakingPoint bp =
      FindBreakingPoint(axis, o, [&](double x, int b) { return Frames(x, b, o.batch, p); });
  EXPECT_TRUE(bp.found);
  EXPECT_NEAR(bp.drop_at_end, 40, 10);
  EXPECT_GT(bp.drop_at_end_lo, o.drop);
  EXPECT_EQ(bp.stop, "interval of the drop excludes the threshold");
}

TEST(FindBreakingPoint, DoesNotStopOnAStraightLineAcrossAWideBracket) {
  // A cliff: 80 % up to x = 3.5, 5 % beyond, and no grid value inside. After the
  // first round the only bracket is the baseline (0) and the end (5): the
  // straight line between them crosses the target at ~0.67 with a narrow
  // bootstrap interval (< tolerance), far from the cliff. The search must not
  // stop there ("interval within tolerance" needs the bracket within tolerance
  // too) but sample inside until the bracket holds the cliff. (Its interval then
  // stays wider than the tolerance, held by the interior values of 16 frames
  // that dip below the target in some resamples, so the budget ends it.)
  const auto p = [](double x) { return x < 3.5 ? 0.8 : 0.05; };
  BreakingAxis axis;
  axis.name = axis.label = "noise_level";
  axis.inside = 0;
  axis.end = 5;
  axis.tolerance = 1.5;
  BreakingOptions o = Options();
  o.max_frames = 960;
  const BreakingPoint bp =
      FindBreakingPoint(axis, o, [&](double x, int b) { return Frames(x, b, o.batch, p); });
  ASSERT_TRUE(bp.found);
  // The first round's answer was the straight line's, with an interval inside the tolerance.
  ASSERT_FALSE(bp.rounds.empty());
  EXPECT_LT(bp.rounds.front().estimate, 1.5);
  EXPECT_LE(bp.rounds.front().hi - bp.rounds.front().lo, axis.tolerance);
  EXPECT_GT(bp.rounds.size(), 1u);
  EXPECT_GT(bp.frames, bp.rounds.front().frames);
  EXPECT_NEAR(bp.estimate, 3.5, axis.tolerance);
  // A value evaluated on each side of the cliff, within the tolerance of each other.
  double below = 0, above = axis.end;
  for (const auto& q : bp.points) {
    if (q.value < 3.5)
      below = std::max(below, q.value);
    else
      above = std::min(above, q.value);
  }
  EXPECT_LE(above - below, axis.tolerance);
}

TEST(FindBreakingPoint, RejectsBadOptions) {
  BreakingAxis axis;
  axis.name = axis.label = "noise_level";
  axis.inside = 0;
  axis.end = 5;
  BreakingOptions o = Options();
  auto none = [](double, int) { return std::vector<eval::Record>{}; };
  o.metric = "11deg5cm";
  EXPECT_THROW(FindBreakingPoint(axis, o, none), InputError);
  o = Options();
  o.drop = 0;
  EXPECT_THROW(FindBreakingPoint(axis, o, none), InputError);
  o = Options();
  axis.grid = {7};  // beyond end
  EXPECT_THROW(
      FindBreakingPoint(
          axis, o, [&](double x, int b) { return Frames(x, b, 4, [](double) { return 1.0; }); }),
      InputError);
  EXPECT_EQ(ReportedMetricIndex("10deg5cm"), 9);
}

}  // namespace
}  // namespace rbpsim::coverage

namespace rbpsim::coverage {
namespace {

// A fall smaller than the drop within the range, with noisy frames: the search
// keeps adding frames at the end until the budget is spent.
TEST(FindBreakingPoint, UndecidedSearchEndsAtTheBudget) {
  const auto p = [](double x) { return 0.8 - 0.012 * x; };
  BreakingAxis axis;
  axis.name = axis.label = "noise_level";
  axis.inside = 1;
  axis.end = 8;
  axis.grid = {2, 4};
  axis.tolerance = 0.7;
  BreakingOptions o = Options();
  o.batch = 2;
  o.max_frames = 40;
  const BreakingPoint bp =
      FindBreakingPoint(axis, o, [&](double x, int b) { return Frames(x, b, o.batch, p); });
  EXPECT_LE(bp.frames, o.max_frames);
  EXPECT_FALSE(bp.stop.empty());
}

}  // namespace
}  // namespace rbpsim::coverage
