// End-to-end: `rbpsim report --run DIR [--out FILE]` writes the HTML page of a run
// folder; missing or malformed inputs exit 2 naming the file and write nothing.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "core/fs.h"
#include "report/metrics_json.h"
#include "report/records_io.h"
#include "testing/run_rbpsim.h"
#include "testing/temp_dir.h"

namespace rbpsim::report {
namespace {

using ::rbpsim::testing::FreshTempDir;
using ::testing::HasSubstr;

using ::rbpsim::testing::RunRbpsim;
using ::rbpsim::testing::RunResult;

// A run folder as `rbpsim eval` writes it: two noise cells, one failure.
void WriteRun(const fs::path& dir) {
  std::vector<eval::Record> records;
  for (int f = 0; f < 4; ++f) {
    eval::Record r;
    r.suite = "unit";
    r.frame = f;
    r.instance = 1;
    r.category = f % 2 ? Category::kBowl : Category::kLaptop;
    r.factors = {{"axis", "noise_level"}, {"noise_level", f < 2 ? "0" : "1"}};
    r.gt.camera_from_object.t = Vec3d(0, 0, 0.9);
    r.gt.size = Vec3d(0.2, 0.1, 0.2);
    if (f != 3) {
      r.has_prediction = true;
      r.score = 1.0;
      r.pred = r.gt;
      r.pred.camera_from_object.t.x() += 0.01 * f;
      r.errors = eval::ComputeErrors(r.pred, r.gt, r.category, true);
    } else {
      r.failure = "not detected";
    }
    records.push_back(r);
  }
  WriteRecordsJsonl(dir / "records.jsonl", records);
  WriteMetricsJson(dir / "metrics.json", records, {"unit", 3, "oracle", "abc", 4, {}});
}

TEST(ReportCommand, WritesIndexHtmlIntoTheRunFolderOrOut) {
  const fs::path dir = FreshTempDir("rbpsim_report_command_test_ok");
  WriteRun(dir);
  RunResult r = RunRbpsim("report --run " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string html = ReadFile(dir / "index.html");
  EXPECT_THAT(html, HasSubstr("<!DOCTYPE html>"));
  EXPECT_THAT(html, HasSubstr("id=\"axis-noise_level\""));
  EXPECT_THAT(html, HasSubstr("not detected"));
  r = RunRbpsim("report --run " + dir.string() + " --out " + (dir / "other.html").string() +
                " --sweep-metrics IoU75_true 5deg2cm");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string other = ReadFile(dir / "other.html");
  EXPECT_THAT(other, HasSubstr("IoU75 (exact IoU)"));
  EXPECT_NE(other, html);
  fs::remove_all(dir);
}

TEST(ReportCommand, CompareWritesTheSideBySidePage) {
  const fs::path a = FreshTempDir("rbpsim_report_command_test_cmp_a"),
                 b = FreshTempDir("rbpsim_report_command_test_cmp_b"),
                 out = FreshTempDir("rbpsim_report_command_test_cmp_out");
  WriteRun(a);
  WriteRun(b);
  fs::remove_all(out);
  RunResult r = RunRbpsim("report --compare " + a.string() + " " + b.string() + " --out " +
                          out.string() + " --bootstrap 200");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(ReadFile(out / "index.html"), HasSubstr("rbpsim comparison"));
  // Runs with a page are linked relative to the comparison's folder.
  WriteFileAtomic(a / "index.html", "<!DOCTYPE html>");
  r = RunRbpsim("report --compare " + a.string() + " " + b.string() + " --out " + out.string() +
                " --bootstrap 200");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(ReadFile(out / "index.html"),
              HasSubstr("<a href=\"../" + a.filename().string() + "/index.html\">"));
  EXPECT_THAT(ReadFile(out / "compare.json"), HasSubstr("\"rbpsim.compare\""));
  // A missing run: exit 2 naming it, the old page left as it was.
  const std::string before = ReadFile(out / "index.html");
  r = RunRbpsim("report --compare " + a.string() + " " + (a / "nope").string() + " --out " +
                out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("nope: not a folder"));
  EXPECT_EQ(ReadFile(out / "index.html"), before);
  r = RunRbpsim("report --compare " + a.string() + " " + b.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--out DIR is required"));
  for (const fs::path& d : {a, b, out}) fs::remove_all(d);
}

TEST(ReportCommand, BadInputExitsTwoNamingTheFile) {
  const fs::path dir = FreshTempDir("rbpsim_report_command_test_bad");
  RunResult r = RunRbpsim("report --run " + (dir / "nope").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("nope: not a folder"));

  r = RunRbpsim("report --run " + dir.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr((dir / "metrics.json").string() + ": missing"));

  WriteFileAtomic(dir / "metrics.json", "[1, 2");
  r = RunRbpsim("report --run " + dir.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr((dir / "metrics.json").string() + ": malformed JSON"));

  WriteRun(dir);
  WriteFileAtomic(dir / "records.jsonl", "{\"suite\": 3}\n");
  r = RunRbpsim("report --run " + dir.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr((dir / "records.jsonl").string() + ":1"));

  WriteRun(dir);
  r = RunRbpsim("report --run " + dir.string() + " --sweep-metrics 3deg");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("unknown sweep metric \"3deg\""));
  r = RunRbpsim("report --run " + dir.string() + " --out " + (dir / "no/such/dir/x.html").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "index.html"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rbpsim::report
