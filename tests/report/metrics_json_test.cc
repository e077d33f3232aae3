#include "report/metrics_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"

namespace rbpsim::report {
namespace {

using ::testing::HasSubstr;

std::vector<eval::Record> Records() {
  std::vector<eval::Record> records;
  for (int f = 0; f < 4; ++f) {
    eval::Record r;
    r.suite = "unit";
    r.frame = f;
    r.instance = 1;
    r.category = f % 2 ? Category::kCan : Category::kCamera;
    r.gt.camera_from_object.t = Vec3d(0, 0, 1);
    r.gt.size = Vec3d(0.1, 0.2, 0.1);
    r.factors["noise"] = f < 2 ? "0" : "1";
    r.factors["visib_fract"] = std::to_string(0.5 + 0.1 * f);  // per object: not a cell
    if (f != 3) {
      r.has_prediction = true;
      r.score = 0.5;
      r.pred = r.gt;
      r.errors = eval::ComputeErrors(r.pred, r.gt, r.category, true);
    } else {
      r.failure = "too few points";
    }
    records.push_back(r);
  }
  return records;
}

TEST(MetricsJson, SchemaOverallPerClassAndCells) {
  RunInfo run{"unit", 7, "oracle", "abc123", 4, {{"estimate_s", 0.5}}};
  const auto doc = BuildMetricsJson(Records(), run);
  EXPECT_EQ(doc["schema"], "rbpsim.metrics");
  EXPECT_EQ(doc["schema_version"], kMetricsSchemaVersion);
  EXPECT_EQ(doc["run"]["estimator"], "oracle");
  EXPECT_EQ(doc["run"]["seed"], 7);
  EXPECT_EQ(doc["run"]["timing"]["estimate_s"], 0.5);
  EXPECT_EQ(doc["grids"]["iou"].size(), 101u);
  EXPECT_EQ(doc["grids"]["degree"].back(), 360.0);
  EXPECT_EQ(doc["overall"]["counts"]["objects"], 4);
  EXPECT_EQ(doc["overall"]["counts"]["failures"], 1);
  // camera: 2/2 perfect; can: 1 of 2 predicted -> IoU AP 50 (recall 1/2 at precision 1).
  EXPECT_NEAR(doc["per_class"]["camera"]["percent"]["IoU50"].get<double>(), 100.0, 1e-9);
  EXPECT_NEAR(doc["per_class"]["can"]["percent"]["IoU50_true"].get<double>(), 50.0, 1e-4);
  EXPECT_NEAR(doc["overall"]["percent"]["IoU50"].get<double>(), 75.0, 1e-4);
  EXPECT_EQ(doc["per_class"]["can"]["curves"]["ap_iou_true"].size(), 101u);
  ASSERT_EQ(doc["per_cell"].size(), 2u);
  EXPECT_EQ(doc["per_cell"]["noise=1"]["factors"]["noise"], "1");
  EXPECT_FALSE(doc["per_cell"]["noise=1"]["factors"].contains("visib_fract"));
  EXPECT_FALSE(doc["per_cell"]["noise=1"]["overall"].contains("curves"));
  EXPECT_EQ(doc["per_cell"]["noise=0"]["overall"]["counts"]["objects"], 2);
}

TEST(MetricsJson, WriteReadAndRejectBadFiles) {
  const fs::path dir = fs::temp_directory_path() / "rbpsim_metrics_json_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path path = dir / "metrics.json";
  WriteMetricsJson(path, Records(), RunInfo{});
  EXPECT_EQ(ReadMetricsJson(path)["run"]["commit"], "unknown");

  WriteFileAtomic(path, "{\"schema\": \"rbpsim.metrics\", ");
  try {
    ReadMetricsJson(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.string() + ": malformed JSON"));
  }
  WriteFileAtomic(path, "{\"schema\": \"rbpsim.metrics\", \"schema_version\": 99}");
  try {
    ReadMetricsJson(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("unsupported schema_version 99"));
  }
  WriteFileAtomic(path, "[]");
  EXPECT_THROW(ReadMetricsJson(path), InputError);
}

}  // namespace
}  // namespace rbpsim::report
