// Reproduces the official RBP-Pose evaluation's numbers stored in
// tests/eval/data/official_agreement.json (all six classes, mugs with and
// without visible handle, some failures, predictions swapped between
// same-class objects so matching must cross objects), or in the fixture named
// by $RBPSIM_AGREEMENT_FIXTURE.
//
// Both are written by tools/official_agreement.py, which draws the objects
// (numpy, seeded), runs the official compute_degree_cm_mAP of a user-fetched
// copy of lolrudy/RBP_Pose on them (eval_precise grids, iou_pose_thres=0.1,
// use_matches_for_pose=True) and, for "official_true", the same official
// matching with an exact oriented-box IoU in place of the legacy one. With
// --test it runs this binary on its fixture and reports the largest
// difference, which every test here prints. The committed fixture:
//   /usr/bin/python3 tools/official_agreement.py --official RBP_Pose --frames 60
//       --seed 11 --out tests/eval/data/official_agreement.json

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "core/fs.h"
#include "eval/summary.h"

namespace rbpsim::eval {
namespace {

using json = nlohmann::json;

// Objects in the committed fixture.
constexpr size_t kCommittedObjects = 185;

Mat3d ToMat(const json& j) {
  Mat3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = j[r][c].get<double>();
  return m;
}
Vec3d ToVec(const json& j) {
  return Vec3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

fs::path FixturePath() {
  const char* env = std::getenv("RBPSIM_AGREEMENT_FIXTURE");
  if (env && *env) return env;
  return fs::path(RBPSIM_SOURCE_DIR) / "tests/eval/data/official_agreement.json";
}

class OfficialAgreement : public ::testing::Test {
 protected:
  void SetUp() override {
    doc_ = json::parse(ReadFile(FixturePath()));
    for (const json& o : doc_["objects"]) {
      Record r;
      r.suite = "agreement";
      r.frame = o["frame"];
      r.instance = o["instance"];
      r.category = CategoryFromId(o["class_id"].get<int>() - 1);  // file is 1-based
      r.handle_visible = o["handle"].get<int>() != 0;
      // R as given (rounded to 1e-7, so only nearly orthonormal), like the official input.
      r.gt.camera_from_object = {ToMat(o["gt_R"]), ToVec(o["gt_t"])};
      r.gt.size = ToVec(o["gt_s"]);
      if (!o["pred"].is_null()) {
        const json& p = o["pred"];
        r.has_prediction = true;
        r.score = p["score"];
        r.pred.camera_from_object = {ToMat(p["R"]), ToVec(p["t"])};
        r.pred.size = ToVec(p["s"]);
        r.errors = ComputeErrors(r.pred, r.gt, r.category, r.handle_visible);
      }
      records_.push_back(r);
    }
    summary_ = Summarize(records_);
  }

  void TearDown() override {
    std::printf("official_agreement: %d values compared, largest difference %.3g points\n",
                compared_, largest_);
  }

  // The issue asks for 0.1 points; the implementation matches to rounding.
  static constexpr double kTolerancePoints = 1e-6;

  // EXPECT_NEAR to kTolerancePoints, keeping the largest difference.
  void ExpectNear(double ours, double theirs, const std::string& what) {
    EXPECT_NEAR(ours, theirs, kTolerancePoints) << what;
    largest_ = std::max(largest_, std::abs(ours - theirs));
    ++compared_;
  }
  // Points on a curve of APs in [0, 1].
  void ExpectCurve(const std::vector<double>& ours, const json& theirs, const std::string& what) {
    ASSERT_EQ(ours.size(), theirs.size()) << what;
    for (size_t i = 0; i < ours.size(); ++i)
      ExpectNear(100 * ours[i], 100 * theirs[i].get<double>(), what + " " + std::to_string(i));
  }

  int compared_ = 0;
  double largest_ = 0.0;

  json doc_;
  std::vector<Record> records_;
  Summary summary_;
};

TEST_F(OfficialAgreement, FixtureCoversAllClasses) {
  if (FixturePath() == fs::path(RBPSIM_SOURCE_DIR) / "tests/eval/data/official_agreement.json") {
    EXPECT_EQ(records_.size(), kCommittedObjects);
  }
  EXPECT_EQ(summary_.per_class.size(), 6u);
  EXPECT_GT(summary_.mean.num_failures, 0);
}

TEST_F(OfficialAgreement, ReportedMetricsPerClassAndMean) {
  for (int c = -1; c < kNumCategories; ++c) {
    const std::string name = c < 0 ? "mean" : std::string(CategoryName(CategoryFromId(c)));
    const Metrics& m = c < 0 ? summary_.mean : summary_.per_class.at(CategoryFromId(c));
    const json& legacy = doc_["official_legacy"][name]["reported"];
    const json& truth = doc_["official_true"][name]["reported"];
    SCOPED_TRACE(name);
    const std::pair<const char*, double> ours[] = {
        {"iou25", m.iou25},         {"iou50", m.iou50},          {"iou75", m.iou75},
        {"deg5_cm2", m.deg5_cm2},   {"deg5_cm5", m.deg5_cm5},    {"deg10_cm2", m.deg10_cm2},
        {"deg10_cm5", m.deg10_cm5}, {"deg10_cm10", m.deg10_cm10}};
    for (const auto& [key, value] : ours) ExpectNear(value, legacy[key].get<double>(), key);
    ExpectNear(m.iou25_true, truth["iou25"].get<double>(), "iou25_true");
    ExpectNear(m.iou50_true, truth["iou50"].get<double>(), "iou50_true");
    ExpectNear(m.iou75_true, truth["iou75"].get<double>(), "iou75_true");
  }
}

// The mean curves; per class too where the fixture has them.
TEST_F(OfficialAgreement, CurvesOnThePreciseGrids) {
  for (int c = -1; c < kNumCategories; ++c) {
    const std::string name = c < 0 ? "mean" : std::string(CategoryName(CategoryFromId(c)));
    const Metrics& m = c < 0 ? summary_.mean : summary_.per_class.at(CategoryFromId(c));
    const json& legacy = doc_["official_legacy"][name];
    if (!legacy.contains("ap_iou")) continue;
    SCOPED_TRACE(name);
    ExpectCurve(m.ap_iou_legacy, legacy["ap_iou"], "IoU legacy");
    ExpectCurve(m.ap_iou_true, doc_["official_true"][name]["ap_iou"], "IoU true");
    ExpectCurve(m.ap_degree, legacy["ap_degree"], "degree at 100 cm");
    ExpectCurve(m.ap_shift, legacy["ap_shift"], "shift at 360 deg");
  }
}

}  // namespace
}  // namespace rbpsim::eval
