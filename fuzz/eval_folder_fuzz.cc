// Eval and train folders as `rbpsim regress` and `rbpsim report` read them
// (report/regress_report.h, report/html_report.h, report/train_report.h):
// base/ and run/ with metrics.json and records.jsonl, and train/log.csv +
// options.json, as an "@@ path" archive (fuzz_files.h). run/examples.json is
// read by the HTML report when the archive has one.
#include <vector>

#include "core/error.h"
#include "eval/regression.h"
#include "fuzz_files.h"
#include "report/html_report.h"
#include "report/regress_report.h"
#include "report/train_report.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rbpsim;
  const fuzz::fs::path root = fuzz::FreshScratch();
  fuzz::WriteArchive(root, fuzz::AsView(data, size));
  try {
    const report::EvalFolder base = report::ReadEvalFolder(root / "base");
    const report::EvalFolder run = report::ReadEvalFolder(root / "run");
    report::CheckComparable(base, run);
    eval::RegressionOptions options;
    options.resamples = 100;  // the least Check() allows: statistics are not under test
    options.bootstrap = 100;
    const eval::RegressionResult result = eval::CompareRuns(base.records, run.records, options);
    report::RegressionText(result, base, run);
    report::RegressionMarkdown(result, base, run);
    report::RegressionJson(result, base, run);
  } catch (const InputError&) {
  }
  try {
    report::HtmlReportOptions html;
    html.bootstrap_draws = 100;  // the least Check() allows (intervals are not under test)
    report::WriteHtmlReport(root / "run", root / "index.html", html);
  } catch (const InputError&) {
  }
  try {
    report::WriteTrainReport(root / "train", root / "train.html", 10);
  } catch (const InputError&) {
  }
  return 0;
}
