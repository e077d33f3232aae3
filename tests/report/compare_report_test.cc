// `report --compare`: runs side by side. Paired runs (same objects) get the
// regression module's paired difference, intervals and p; runs of other frames
// independent bootstraps; identical runs differ by exactly 0; every figure's
// interval contains it; the page links each run's report relative to itself.

#include "report/compare_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "eval/summary.h"

namespace rbpsim::report {
namespace {

using ::testing::HasSubstr;

// 30 frames of 3 objects; `rotation_deg` of error on every second object, a
// failure every 7th.
std::vector<eval::Record> Records(const std::string& suite, double rotation_deg) {
  std::vector<eval::Record> records;
  for (int f = 0; f < 30; ++f)
    for (int k = 0; k < 3; ++k) {
      eval::Record r;
      r.suite = suite;
      r.frame = f;
      r.instance = k + 1;
      r.category = kAllCategories[(f + k) % kNumCategories];
      r.score = 0.5 + 0.01 * k;
      r.gt.camera_from_object = {AxisAngle(Vec3d(0, 1, 0), 0.1 * f),
                                 Vec3d(0.25 * k - 0.25, 0, 0.8)};
      r.gt.size = Vec3d(0.1, 0.12, 0.09);
      r.handle_visible = true;
      if ((f * 3 + k) % 7 == 3) {
        r.failure = "not detected";
      } else {
        r.has_prediction = true;
        r.pred = r.gt;
        const double angle = ((f + k) % 2 ? rotation_deg : 1.0) + 0.2 * (f % 5);
        r.pred.camera_from_object.R =
            AxisAngle(Vec3d(1, 0, 0), angle * M_PI / 180) * r.gt.camera_from_object.R;
        r.pred.camera_from_object.t += Vec3d(0.004 * (f % 4), 0, 0);
        r.errors = eval::ComputeErrors(r.pred, r.gt, r.category, true);
      }
      records.push_back(r);
    }
  return records;
}

EvalFolder Folder(const std::string& dir, const std::string& estimator,
                  std::vector<eval::Record> records) {
  EvalFolder f;
  f.dir = dir;
  f.metrics = {{"run", {{"suite", records[0].suite}, {"seed", 1}, {"estimator", estimator}}}};
  f.records = std::move(records);
  return f;
}

CompareOptions Fast() {
  CompareOptions o;
  o.bootstrap = 500;
  o.resamples = 500;
  return o;
}

TEST(CompareReport, PairedRunsGetTheirDifferenceIntervalAndP) {
  const auto a = Records("ci", 3), b = Records("ci", 12);
  const CompareResult r = CompareEvalFolders(
      {Folder("runs/a", "icp", a), Folder("runs/b", "rbp", b)}, Fast(), "runs/cmp");
  const auto va = eval::ReportedValues(eval::Summarize(a).mean);
  const auto vb = eval::ReportedValues(eval::Summarize(b).mean);
  const auto& metrics = r.json["metrics"];
  ASSERT_EQ(metrics.size(), static_cast<size_t>(eval::kNumReported + 1));
  bool some_change = false;
  for (int k = 0; k < eval::kNumReported; ++k) {
    const auto& m = metrics[k];
    SCOPED_TRACE(m["name"].get<std::string>());
    EXPECT_EQ(m["values"][0]["value"].get<double>(), va[k]);
    EXPECT_EQ(m["values"][1]["value"].get<double>(), vb[k]);
    for (int i = 0; i < 2; ++i) {
      EXPECT_LE(m["values"][i]["ci"][0].get<double>(), m["values"][i]["value"].get<double>());
      EXPECT_GE(m["values"][i]["ci"][1].get<double>(), m["values"][i]["value"].get<double>());
    }
    EXPECT_TRUE(m["differences"][0].is_null());
    const auto& d = m["differences"][1];
    EXPECT_DOUBLE_EQ(d["difference"].get<double>(), vb[k] - va[k]);
    EXPECT_TRUE(d["paired"].get<bool>());
    EXPECT_TRUE(d["p"].is_number());
    EXPECT_LE(d["ci"][0].get<double>(), d["difference"].get<double>() + 1e-9);
    EXPECT_GE(d["ci"][1].get<double>(), d["difference"].get<double>() - 1e-9);
    some_change = some_change || va[k] != vb[k];
  }
  EXPECT_TRUE(some_change);
  // 5deg: 3 -> 12 degrees on half the objects is a clear drop.
  EXPECT_LT(metrics[7]["differences"][1]["ci"][1].get<double>(), 0);
  EXPECT_LT(metrics[7]["differences"][1]["p"].get<double>(), 0.01);
  EXPECT_EQ(metrics[11]["name"], "failure_rate");
  EXPECT_DOUBLE_EQ(metrics[11]["differences"][1]["difference"].get<double>(), 0.0);
  EXPECT_THAT(r.html, HasSubstr("<code>runs/a</code>"));
  EXPECT_THAT(r.html, HasSubstr("rbp (b) − reference"));
}

TEST(CompareReport, IdenticalRunsDifferByExactlyZeroAndOtherFramesAreUnpaired) {
  const auto a = Records("ci", 5);
  CompareResult same = CompareEvalFolders({Folder("a", "x", a), Folder("b", "x", a)}, Fast());
  for (int k = 0; k < eval::kNumReported; ++k) {
    const auto& d = same.json["metrics"][k]["differences"][1];
    EXPECT_EQ(d["difference"].get<double>(), 0.0);
    EXPECT_EQ(d["ci"][0].get<double>(), 0.0);
    EXPECT_EQ(d["ci"][1].get<double>(), 0.0);
  }
  const CompareResult other =
      CompareEvalFolders({Folder("a", "x", a), Folder("c", "x", Records("val", 5))}, Fast());
  const auto& d = other.json["metrics"][1]["differences"][1];
  EXPECT_FALSE(d["paired"].get<bool>());
  EXPECT_TRUE(d["p"].is_null());
  // Same records under another suite name: the same values, a non-degenerate interval.
  EXPECT_DOUBLE_EQ(d["difference"].get<double>(), 0.0);
  EXPECT_LT(d["ci"][0].get<double>(), 0.0);
  EXPECT_GT(d["ci"][1].get<double>(), 0.0);
  EXPECT_THAT(other.html, HasSubstr("independent bootstraps"));
}

TEST(CompareReport, NeedsTwoRunsAndSaneOptions) {
  EXPECT_THROW(CompareEvalFolders({Folder("a", "x", Records("ci", 5))}), InputError);
  CompareOptions o;
  o.confidence = 1.5;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace rbpsim::report
