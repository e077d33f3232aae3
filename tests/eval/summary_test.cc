#include "eval/summary.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace rbpsim::eval {
namespace {

Record MakeRecord(int frame, Category category, const Box9D& gt, const Box9D* pred, double score) {
  Record r;
  r.suite = "test";
  r.frame = frame;
  r.instance = 1;
  r.category = category;
  r.gt = gt;
  r.score = score;
  if (pred) {
    r.has_prediction = true;
    r.pred = *pred;
    r.errors = ComputeErrors(r.pred, r.gt, category, r.handle_visible);
  } else {
    r.failure = "too few points";
  }
  return r;
}

Box9D BoxAt(const Vec3d& t, const Vec3d& size = Vec3d(0.1, 0.1, 0.1)) {
  Box9D b;
  b.camera_from_object.t = t;
  b.size = size;
  return b;
}

TEST(Summary, PerfectPredictionsScoreHundred) {
  std::vector<Record> records;
  for (int f = 0; f < 10; ++f)
    for (Category c : kAllCategories) {
      const Box9D gt = BoxAt(Vec3d(0.1 * CategoryId(c), 0, 1));
      records.push_back(MakeRecord(f, c, gt, &gt, 0.5));
    }
  const Summary s = Summarize(records);
  EXPECT_EQ(s.per_class.size(), 6u);
  for (double v : {s.mean.iou25, s.mean.iou50, s.mean.iou75, s.mean.iou25_true, s.mean.iou50_true,
                   s.mean.iou75_true, s.mean.deg5_cm2, s.mean.deg5_cm5, s.mean.deg10_cm2,
                   s.mean.deg10_cm5, s.mean.deg10_cm10})
    EXPECT_NEAR(v, 100.0, 1e-9);
  EXPECT_EQ(s.mean.num_objects, 60);
  EXPECT_EQ(s.mean.failure_rate, 0.0);
  EXPECT_EQ(s.mean.rotation_deg.p90, 0.0);
}

// Three camera images, one object each; a pure x shift d of a 0.1 m cube gives
// true IoU (0.1 - d) / (0.1 + d). IoUs 0.6, 0.3, 0.8 with scores 0.9, 0.8, 0.7:
// at IoU 0.5 the matches are TP FP TP: precision 1, 1/2, 2/3, recall 1/3, 1/3, 2/3,
// AP = 1/3 * 1 + 1/3 * 2/3 = 5/9. At 0.25 all match: AP 1. At 0.75 only the
// third (precision 1/3): AP = 1/3 * 1/3 = 1/9.
TEST(Summary, HandWorkedIouAp) {
  std::vector<Record> records;
  const double ious[] = {0.6, 0.3, 0.8}, scores[] = {0.9, 0.8, 0.7};
  for (int f = 0; f < 3; ++f) {
    const Box9D gt = BoxAt(Vec3d(0, 0, 1));
    const double d = 0.1 * (1 - ious[f]) / (1 + ious[f]);
    const Box9D pred = BoxAt(Vec3d(d, 0, 1));
    records.push_back(MakeRecord(f, Category::kCamera, gt, &pred, scores[f]));
  }
  const Summary s = Summarize(records);
  ASSERT_EQ(s.per_class.count(Category::kCamera), 1u);
  const Metrics& m = s.per_class.at(Category::kCamera);
  EXPECT_NEAR(m.iou25_true, 100.0, 1e-4);
  EXPECT_NEAR(m.iou50_true, 100.0 * 5 / 9, 1e-4);
  EXPECT_NEAR(m.iou75_true, 100.0 / 9, 1e-4);
  // Only one class present: the mean is that class.
  EXPECT_NEAR(s.mean.iou50_true, m.iou50_true, 1e-12);
  // Shifts 2.5, 5.38, 1.11 cm, no rotation error: all three are matched at legacy
  // IoU 0.1 (legacy >= true here), so 5deg2cm has TP only for the third (score
  // rank 3): AP = 1/3 * 1/3; 5deg5cm: TP FP TP -> 5/9; 10deg10cm: 1.
  EXPECT_NEAR(m.deg5_cm2, 100.0 / 9, 1e-4);
  EXPECT_NEAR(m.deg5_cm5, 100.0 * 5 / 9, 1e-4);
  EXPECT_NEAR(m.deg10_cm10, 100.0, 1e-4);
  EXPECT_NEAR(m.translation_cm.median, 2.5, 1e-9);
}

// A failure lowers the IoU APs (its ground truth is never matched) but not the
// pose APs, which the official code computes on pairs matched at IoU 0.1 only.
TEST(Summary, FailuresCountInIouApOnly) {
  std::vector<Record> records;
  for (int f = 0; f < 4; ++f) {
    const Box9D gt = BoxAt(Vec3d(0, 0, 1));
    records.push_back(MakeRecord(f, Category::kLaptop, gt, f == 3 ? nullptr : &gt, 1.0 - 0.1 * f));
  }
  const Summary s = Summarize(records);
  EXPECT_NEAR(s.mean.iou50, 75.0, 1e-4);
  EXPECT_NEAR(s.mean.iou50_true, 75.0, 1e-4);
  EXPECT_NEAR(s.mean.deg5_cm2, 100.0, 1e-9);
  EXPECT_EQ(s.mean.num_failures, 1);
  EXPECT_NEAR(s.mean.failure_rate, 0.25, 1e-12);
}

// Two mugs in one image; each prediction sits exactly on the other's ground
// truth. Greedy matching pairs them crosswise, so every AP is 100.
TEST(Summary, MatchesAcrossObjectsOfOneImage) {
  const Box9D a = BoxAt(Vec3d(-0.2, 0, 1)), b = BoxAt(Vec3d(0.2, 0, 1));
  std::vector<Record> records = {MakeRecord(0, Category::kMug, a, &b, 0.9),
                                 MakeRecord(0, Category::kMug, b, &a, 0.8)};
  records[1].instance = 2;
  const Summary s = Summarize(records);
  EXPECT_NEAR(s.mean.iou75_true, 100.0, 1e-9);
  EXPECT_NEAR(s.mean.iou75, 100.0, 1e-9);
  EXPECT_NEAR(s.mean.deg5_cm2, 100.0, 1e-9);
  // Per-record errors are against the record's own ground truth.
  EXPECT_NEAR(s.mean.translation_cm.mean, 40.0, 1e-9);
}

TEST(Summary, GroupsByFactorAndCell) {
  std::vector<Record> records;
  for (int f = 0; f < 6; ++f) {
    const Box9D gt = BoxAt(Vec3d(0, 0, 1));
    const Box9D pred = BoxAt(Vec3d(f % 2 ? 0.08 : 0.0, 0, 1));
    Record r = MakeRecord(f, Category::kCan, gt, &pred, 0.5);
    r.factors["noise"] = f % 2 ? "high" : "low";
    r.factors["family"] = "train";
    records.push_back(r);
  }
  const auto by_noise = SummarizeByFactor(records, "noise");
  ASSERT_EQ(by_noise.size(), 2u);
  EXPECT_NEAR(by_noise.at("low").mean.deg5_cm2, 100.0, 1e-9);
  EXPECT_NEAR(by_noise.at("high").mean.deg5_cm2, 0.0, 1e-9);
  EXPECT_EQ(by_noise.at("high").mean.num_objects, 3);
  const auto by_cell = SummarizeByCell(records);
  ASSERT_EQ(by_cell.size(), 2u);
  EXPECT_EQ(by_cell.begin()->first, "family=train,noise=high");
}

TEST(Summary, StatsFollowNumpyPercentile) {
  const ErrorStats s = ComputeStats({4, 1, 3, 2});
  EXPECT_NEAR(s.mean, 2.5, 1e-12);
  EXPECT_NEAR(s.median, 2.5, 1e-12);
  EXPECT_NEAR(s.p90, 3.7, 1e-12);  // numpy.percentile([1,2,3,4], 90)
}

TEST(Summary, OptionsCheckRejectsBadGrids) {
  SummaryOptions options;
  options.iou_thresholds = {0.1, 0.25, 0.5};
  EXPECT_THROW(options.Check(), InputError);
  options = SummaryOptions();
  options.degree_thresholds = {5, 1};
  EXPECT_THROW(options.Check(), InputError);
  EXPECT_NO_THROW(SummaryOptions().Check());
}

}  // namespace
}  // namespace rbpsim::eval
