// `rbpsim report`: the self-contained HTML page of an eval run folder
// (report/html_report.h) or of a train run folder (report/train_report.h, which
// also prints the summary table). Reads DIR/metrics.json (+ DIR/records.jsonl when present) and
// writes DIR/index.html, or --out, atomically; bad input is an InputError (exit 2)
// that names the file, and leaves no output behind.

#include <fmt/format.h>

#include <memory>

#include "app/commands.h"
#include "core/error.h"
#include "report/compare_report.h"
#include "report/html_report.h"
#include "report/train_report.h"

namespace rbpsim::app {
namespace {

struct ReportOptions {
  std::string run;
  std::string out;  ///< empty = <run>/index.html
  report::HtmlReportOptions html;
  int64_t window = 250;              ///< train runs: steps per summary row
  std::vector<std::string> compare;  ///< eval folders side by side (first = reference)
  report::CompareOptions compare_stats;
};

void RunReport(const ReportOptions& o) {
  o.html.Check();
  if (!o.compare.empty()) {
    if (!o.run.empty()) ThrowInputError("report: give --run or --compare, not both");
    if (o.out.empty()) ThrowInputError("report --compare: --out DIR is required");
    std::vector<fs::path> dirs(o.compare.begin(), o.compare.end());
    report::WriteCompareReport(dirs, o.out, o.compare_stats);
    fmt::print("wrote {}/index.html and compare.json\n", o.out);
    return;
  }
  if (o.run.empty()) ThrowInputError("report: --run DIR or --compare A B [...] is required");
  std::error_code ec;
  if (!fs::is_directory(o.run, ec)) ThrowInputError("--run {}: not a folder", o.run);
  const fs::path out = o.out.empty() ? fs::path(o.run) / "index.html" : fs::path(o.out);
  const fs::path run(o.run);
  // A train run folder has log.csv and no metrics.json.
  if (!fs::exists(run / "metrics.json", ec) && fs::exists(run / "log.csv", ec)) {
    const auto windows = report::WriteTrainReport(run, out, o.window);
    fmt::print("{}wrote {}\n", report::TrainSummaryMarkdown(windows), out.string());
    return;
  }
  report::WriteHtmlReport(o.run, out, o.html);
  fmt::print("wrote {}\n", out.string());
}

}  // namespace

void AddReportCommand(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Write the self-contained HTML report (index.html) of an eval or train run folder");
  cmd->add_option("--run", o->run,
                  "Run folder of `rbpsim eval` (metrics.json) or `rbpsim train` (log.csv)");
  cmd->add_option("--compare", o->compare,
                  "Eval folders side by side with differences and 95 % intervals against the "
                  "first (writes --out DIR/index.html + compare.json)")
      ->expected(2, 64);
  cmd->add_option("--bootstrap", o->html.bootstrap_draws,
                  "Bootstrap draws of the 95 % intervals over frames")
      ->capture_default_str();
  cmd->add_option("--window", o->window, "Train runs: steps per row of the summary table")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", o->out,
                  "Output HTML file (default: <run>/index.html); with --compare, the folder");
  cmd->add_option("--sweep-metrics", o->html.sweep_metrics,
                  "metrics.json percent keys plotted against each sweep axis")
      ->capture_default_str();
  cmd->add_option("--rot-cdf-max", o->html.rotation_cdf_max_deg,
                  "Rotation-error CDF x range in degrees (0 = from the data)")
      ->capture_default_str();
  cmd->add_option("--trans-cdf-max", o->html.translation_cdf_max_cm,
                  "Translation-error CDF x range in cm (0 = from the data)")
      ->capture_default_str();
  cmd->callback([o] {
    o->compare_stats.bootstrap = o->html.bootstrap_draws;
    RunReport(*o);
  });
}

}  // namespace rbpsim::app
