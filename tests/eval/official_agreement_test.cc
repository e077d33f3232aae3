// Reproduces the official RBP-Pose evaluation's numbers stored in
// tests/eval/data/official_agreement.json (192 objects in 60 images, all six
// classes, mugs with and without visible handle, 6% failures, predictions swapped
// between same-class objects so matching must cross objects).
//
// How the fixture was made (the harness is not committed, since it runs fetched
// code): objects were drawn by a numpy script (seeded; rotation noise |N(0, 6 deg
// x {0.3, 1, 3})|, translation N(0, 1.2 cm x level), log-size N(0, 0.06 x level),
// coordinates rounded to 1e-7), given to the official compute_degree_cm_mAP
// (lolrudy/RBP_Pose adf0741 evaluation/eval_utils_cass.py, imports of cv2 /
// matplotlib / scipy / skimage / tqdm stubbed) with GT as sRT + NOCS scales and
// predictions as RT + metric sizes, the eval_precise grids, iou_pose_thres=0.1 and
// use_matches_for_pose=True. For "official_true" the official matching ran again
// with compute_3d_iou_new replaced by rbpsim's exact IoUs in the official call
// order. Command: make_fixture.sh 60 11 (gen_and_eval.py --frames 60 --seed 11
// --fixture; agreement dump; gen_and_eval.py ... --true-ious; agreement compare).

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/fs.h"
#include "eval/summary.h"

namespace rbpsim::eval {
namespace {

using json = nlohmann::json;

Mat3d ToMat(const json& j) {
  Mat3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = j[r][c].get<double>();
  return m;
}
Vec3d ToVec(const json& j) {
  return Vec3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

class OfficialAgreement : public ::testing::Test {
 protected:
  void SetUp() override {
    doc_ = json::parse(
        ReadFile(fs::path(RBPSIM_SOURCE_DIR) / "tests/eval/data/official_agreement.json"));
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

  // The issue asks for 0.1 points; the implementation matches to rounding.
  static constexpr double kTolerancePoints = 1e-6;

  json doc_;
  std::vector<Record> records_;
  Summary summary_;
};

TEST_F(OfficialAgreement, FixtureCoversAllClasses) {
  EXPECT_EQ(records_.size(), 192u);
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
    EXPECT_NEAR(m.iou25, legacy["iou25"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.iou50, legacy["iou50"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.iou75, legacy["iou75"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.deg5_cm2, legacy["deg5_cm2"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.deg5_cm5, legacy["deg5_cm5"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.deg10_cm2, legacy["deg10_cm2"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.deg10_cm5, legacy["deg10_cm5"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.deg10_cm10, legacy["deg10_cm10"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.iou25_true, truth["iou25"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.iou50_true, truth["iou50"].get<double>(), kTolerancePoints);
    EXPECT_NEAR(m.iou75_true, truth["iou75"].get<double>(), kTolerancePoints);
  }
}

TEST_F(OfficialAgreement, MeanCurvesOnThePreciseGrids) {
  auto expect_curve = [](const std::vector<double>& ours, const json& theirs, const char* what) {
    ASSERT_EQ(ours.size(), theirs.size()) << what;
    for (size_t i = 0; i < ours.size(); ++i)
      EXPECT_NEAR(100 * ours[i], 100 * theirs[i].get<double>(), kTolerancePoints)
          << what << " " << i;
  };
  const json& legacy = doc_["official_legacy"]["mean"];
  expect_curve(summary_.mean.ap_iou_legacy, legacy["ap_iou"], "IoU legacy");
  expect_curve(summary_.mean.ap_iou_true, doc_["official_true"]["mean"]["ap_iou"], "IoU true");
  expect_curve(summary_.mean.ap_degree, legacy["ap_degree"], "degree at 100 cm");
  expect_curve(summary_.mean.ap_shift, legacy["ap_shift"], "shift at 360 deg");
}

}  // namespace
}  // namespace rbpsim::eval
