#include "report/train_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/error.h"
#include "core/fs.h"

namespace rbpsim::report {
namespace {

using ::testing::HasSubstr;

// A log.csv as pose/trainer.cc writes it: 10 steps, validation every 4.
std::string LogCsv() {
  std::string csv =
      "iter,lr,total,rot1,corr,sprv_data,con,grad_norm,step_s,data_wait_s,skipped,val_rot_deg,"
      "val_trans_cm,val_size_cm,elapsed_s\n";
  for (int i = 1; i <= 10; ++i) {
    const bool val = i % 4 == 0;
    csv += std::to_string(i) + ",0.0001," + std::to_string(10.0 / i) + ",1,2,3,4,5," +
           std::to_string(1.0 + 0.1 * i) + ",0.01,0," +
           (val ? std::to_string(90.0 / i) + "," + std::to_string(5.0 / i) + ",1" : ",,") + "," +
           std::to_string(60.0 * i) + "\n";
  }
  return csv;
}

fs::path Folder(const std::string& name, const std::string& csv) {
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  if (!csv.empty()) WriteFileAtomic(dir / "log.csv", csv);
  return dir;
}

TEST(TrainReport, ReadsTheLogWithEmptyValidationCells) {
  const fs::path dir = Folder("rbpsim_train_report_read", LogCsv());
  const TrainLog log = ReadTrainLog(dir / "log.csv");
  ASSERT_EQ(log.rows.size(), 10u);
  EXPECT_EQ(log.Column("val_rot_deg"), 11);
  EXPECT_EQ(log.Column("nope"), -1);
  EXPECT_DOUBLE_EQ(log.Values("total")[4], 2.0);
  EXPECT_TRUE(std::isnan(log.Values("val_rot_deg")[0]));
  EXPECT_DOUBLE_EQ(log.Values("val_rot_deg")[3], 22.5);
  fs::remove_all(dir);
}

TEST(TrainReport, WindowsAverageTheLossAndKeepTheLastValidation) {
  const fs::path dir = Folder("rbpsim_train_report_windows", LogCsv());
  const auto w = SummariseTrainLog(ReadTrainLog(dir / "log.csv"), 4);
  ASSERT_EQ(w.size(), 3u);  // 1-4, 5-8, 9-10
  EXPECT_EQ(w[0].first_iter, 1);
  EXPECT_EQ(w[0].last_iter, 4);
  EXPECT_NEAR(w[0].mean_total, (10.0 + 5.0 + 10.0 / 3 + 2.5) / 4, 1e-5);
  EXPECT_NEAR(w[1].val_rot_deg, 90.0 / 8, 1e-5);
  EXPECT_NEAR(w[1].val_trans_cm, 5.0 / 8, 1e-5);
  EXPECT_TRUE(std::isnan(w[2].val_rot_deg));   // no validation in steps 9-10
  EXPECT_NEAR(w[2].median_step_s, 2.0, 1e-9);  // median of {1.9, 2.0}: the upper one
  EXPECT_NEAR(w[2].elapsed_s, 600.0, 1e-9);
  const std::string md = TrainSummaryMarkdown(w);
  EXPECT_THAT(md, HasSubstr("| 5–8 | 8 | "));
  fs::remove_all(dir);
}

TEST(TrainReport, PageHasTheCurvesTableAndEscapedOptions) {
  const fs::path dir = Folder("rbpsim_train_report_page", LogCsv());
  WriteFileAtomic(dir / "options.json", "{\"note\": \"<b>\"}");
  const fs::path out = dir / "index.html";
  WriteTrainReport(dir.string() + "/", out, 5);
  const std::string html = ReadFile(out);
  EXPECT_THAT(html, HasSubstr("Training run rbpsim_train_report_page"));
  EXPECT_THAT(html, HasSubstr("rotation error"));
  EXPECT_THAT(html, HasSubstr("shape (L_shape)"));
  EXPECT_THAT(html, HasSubstr("consistency (L_con)"));
  EXPECT_THAT(html, HasSubstr("&lt;b&gt;"));
  EXPECT_EQ(html.find("<b>"), std::string::npos);
  EXPECT_THAT(html, HasSubstr("<td class=\"num\">6–10</td>"));
  fs::remove_all(dir);
}

TEST(TrainReport, BadLogsNameTheFileAndLine) {
  const fs::path missing = Folder("rbpsim_train_report_missing", "");
  EXPECT_THROW(ReadTrainLog(missing / "log.csv"), InputError);
  const fs::path bad = Folder("rbpsim_train_report_bad", "iter,total\n1,2\n2,x\n");
  try {
    ReadTrainLog(bad / "log.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("log.csv:3: column total"));
  }
  const fs::path short_row = Folder("rbpsim_train_report_short", "iter,total\n1\n");
  EXPECT_THROW(ReadTrainLog(short_row / "log.csv"), InputError);
  const fs::path no_total = Folder("rbpsim_train_report_header", "iter,loss\n1,2\n");
  EXPECT_THROW(ReadTrainLog(no_total / "log.csv"), InputError);
  const fs::path empty = Folder("rbpsim_train_report_empty", "iter,total\n");
  EXPECT_THROW(WriteTrainReport(empty, empty / "index.html", 10), InputError);
  EXPECT_FALSE(fs::exists(empty / "index.html"));
  for (const auto& d : {missing, bad, short_row, no_total, empty}) fs::remove_all(d);
}

// The step column is used as an integer: NaN, 1e300, a fraction or a
// negative number there is bad input, not a cast (undefined behaviour, found
// by fuzz_eval_folder under UBSan).
TEST(TrainReport, StepNumbersMustBeWholeNumbers) {
  for (const char* iter : {"nan", "1e300", "2.5", "-1", ""}) {
    const fs::path dir =
        Folder("rbpsim_train_report_iter", std::string("iter,total\n1,2\n") + iter + ",3\n");
    try {
      SummariseTrainLog(ReadTrainLog(dir / "log.csv"), 1);
      ADD_FAILURE() << "no error for iter \"" << iter << "\"";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("log.csv:3: column iter")) << iter;
    }
    fs::remove_all(dir);
  }
}

}  // namespace
}  // namespace rbpsim::report
