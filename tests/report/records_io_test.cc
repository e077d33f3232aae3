#include "report/records_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "testing/temp_dir.h"

namespace rbpsim::report {
namespace {

using ::rbpsim::testing::FreshTempDir;
using ::testing::HasSubstr;
using json = nlohmann::json;

std::vector<eval::Record> SampleRecords() {
  eval::Record a;
  a.suite = "smoke";
  a.frame = 3;
  a.instance = 2;
  a.category = Category::kMug;
  a.score = 0.75;
  a.handle_visible = false;
  a.factors = {{"noise", "0.5"}, {"family", "held,out"}};
  a.gt.camera_from_object = {AxisAngle(Vec3d(1, 2, 3).normalized(), 0.4), Vec3d(0.1, -0.05, 0.9)};
  a.gt.size = Vec3d(0.12, 0.09, 0.1);
  a.has_prediction = true;
  a.pred = a.gt;
  a.pred.camera_from_object.t += Vec3d(0.01, 0, 0);
  a.errors = eval::ComputeErrors(a.pred, a.gt, a.category, a.handle_visible);
  eval::Record b = a;
  b.instance = 3;
  b.category = Category::kLaptop;
  b.has_prediction = false;
  b.failure = "too few points (3 < 32)";
  b.errors = {};
  b.factors = {{"noise", "1"}};
  return {a, b};
}

TEST(RecordsIo, JsonlRoundTrip) {
  const fs::path path = FreshTempDir("rbpsim_report_test_roundtrip") / "records.jsonl";
  const auto records = SampleRecords();
  WriteRecordsJsonl(path, records);
  const auto back = ReadRecordsJsonl(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].suite, "smoke");
  EXPECT_EQ(back[0].category, Category::kMug);
  EXPECT_FALSE(back[0].handle_visible);
  EXPECT_EQ(back[0].factors, records[0].factors);
  EXPECT_EQ(back[0].gt.camera_from_object.R, records[0].gt.camera_from_object.R);
  EXPECT_NEAR(back[0].errors.translation_cm, 1.0, 1e-9);
  EXPECT_EQ(back[0].errors.iou_true, records[0].errors.iou_true);
  EXPECT_FALSE(back[1].has_prediction);
  EXPECT_EQ(back[1].failure, "too few points (3 < 32)");
}

TEST(RecordsIo, MalformedJsonNamesFileAndLine) {
  const fs::path path = FreshTempDir("rbpsim_report_test_malformed") / "records.jsonl";
  WriteRecordsJsonl(path, SampleRecords());
  WriteFileAtomic(path, ReadFile(path) + "{\"suite\": \"smoke\", \"frame\": \n");
  try {
    ReadRecordsJsonl(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.string() + ":3: malformed JSON"));
  }
  // A number beyond double is nlohmann's out_of_range, not parse_error: it
  // escaped as "internal error", exit 1 (found by fuzz/eval_folder_fuzz.cc,
  // fuzz/regression/eval_folder/number_overflow_1e309).
  WriteRecordsJsonl(path, SampleRecords());
  WriteFileAtomic(path, ReadFile(path) + "{\"suite\": 1e309}\n");
  try {
    ReadRecordsJsonl(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.string() + ":3: malformed JSON"));
    EXPECT_THAT(e.what(), HasSubstr("number overflow"));
  }
}

TEST(RecordsIo, BadFieldsAreNamed) {
  const fs::path dir = FreshTempDir("rbpsim_report_test_fields");
  auto expect_error = [&](const std::string& line, const std::string& what) {
    const fs::path path = dir / "r.jsonl";
    WriteFileAtomic(path, line + "\n");
    try {
      ReadRecordsJsonl(path);
      ADD_FAILURE() << "expected InputError for " << line;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(path.string() + ":1"));
      EXPECT_THAT(e.what(), HasSubstr(what));
    }
  };
  json good = RecordToJson(SampleRecords()[0]);
  json j = good;
  j.erase("gt");
  expect_error(j.dump(), "missing field \"gt\"");
  j = good;
  j["category"] = "teapot";
  expect_error(j.dump(), "teapot");
  j = good;
  j["frame"] = "three";
  expect_error(j.dump(), "field \"frame\" has the wrong type");
  j = good;
  j["pred"]["t"] = {1, 2};
  expect_error(j.dump(), "pred: field \"t\" must be an array of 3 numbers");
  j = good;
  j["gt"]["s"] = {0.1, -0.2, 0.1};
  expect_error(j.dump(), "positive size");
  expect_error("[1, 2]", "a record must be a JSON object");
}

TEST(RecordsIo, MissingFileIsInputError) {
  EXPECT_THROW(ReadRecordsJsonl("/nonexistent/records.jsonl"), InputError);
}

TEST(RecordsIo, CsvIsFlatAndQuoted) {
  const std::string csv = RecordsCsv(SampleRecords());
  std::vector<std::string> lines;
  std::istringstream in(csv);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_THAT(lines[0], HasSubstr("suite,frame,instance,category,score"));
  EXPECT_THAT(lines[0], HasSubstr("gt_R00"));
  EXPECT_THAT(lines[0], HasSubstr("factor.family,factor.noise"));
  EXPECT_THAT(lines[1], HasSubstr("\"held,out\""));
  EXPECT_THAT(lines[2], HasSubstr("too few points (3 < 32)"));
  // Every row has as many fields as the header (commas outside quotes).
  auto count_fields = [](const std::string& s) {
    int n = 1;
    bool quoted = false;
    for (char c : s) {
      if (c == '"') quoted = !quoted;
      if (c == ',' && !quoted) ++n;
    }
    return n;
  };
  EXPECT_EQ(count_fields(lines[1]), count_fields(lines[0]));
  EXPECT_EQ(count_fields(lines[2]), count_fields(lines[0]));
}

}  // namespace
}  // namespace rbpsim::report
