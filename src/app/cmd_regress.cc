// `rbpsim regress`: the CI accuracy gate. Compares an eval folder with a
// baseline eval folder of the same suite, seed and frames (paired, per object;
// statistics in src/eval/regression.h), prints the table, optionally writes it
// as JSON + Markdown, and sets the exit code: 0 pass, 1 a metric is worse with
// the stated confidence and by at least the minimum effect, 2 bad input
// (unreadable or mismatched folders).

#include <fmt/format.h>

#include <cstdio>
#include <memory>

#include "app/commands.h"
#include "core/fs.h"
#include "eval/regression.h"
#include "report/regress_report.h"

namespace rbpsim::app {
namespace {

struct RegressOptions {
  std::string baseline = "reports/baseline";
  std::string run;
  std::string out;  ///< empty: print only
  eval::RegressionOptions stats;
  double max_latency_ratio = 0;  ///< 0 = latency informational
};

void RunRegress(const RegressOptions& o) {
  o.stats.Check();
  if (!o.out.empty()) CheckReplaceableOutput(o.out, "regress.json");
  const report::EvalFolder baseline = report::ReadEvalFolder(o.baseline);
  const report::EvalFolder run = report::ReadEvalFolder(o.run);
  report::CheckComparable(baseline, run);
  const eval::RegressionResult result = eval::CompareRuns(baseline.records, run.records, o.stats);
  const report::LatencyCheck latency = report::CheckLatency(baseline, run, o.max_latency_ratio);
  if (!o.out.empty()) report::WriteRegression(o.out, result, baseline, run, latency);
  fmt::print("{}{}\n", report::RegressionText(result, baseline, run), latency.Text());
  if (!o.out.empty())
    fmt::print("wrote {0}/regress.json and regress.md; side by side: {0}/compare/index.html\n",
               o.out);
  std::fflush(stdout);
  if (result.failed() || latency.failed()) Globals().exit_code = 1;
}

}  // namespace

void AddRegressCommand(CLI::App& app) {
  auto o = std::make_shared<RegressOptions>();
  CLI::App* cmd = app.add_subcommand(
      "regress",
      "Paired comparison of an eval folder with a baseline; exit 1 on a significant drop");
  cmd->add_option("--baseline", o->baseline, "Baseline eval folder")->capture_default_str();
  cmd->add_option("--run", o->run, "Eval folder to check (same suite, seed and frames)")
      ->required();
  cmd->add_option("--confidence", o->stats.confidence,
                  "Family-wise confidence that a failed metric is worse")
      ->capture_default_str();
  cmd->add_option("--min-effect", o->stats.min_effect,
                  "Smallest drop (AP points) that can fail the gate")
      ->capture_default_str();
  cmd->add_option("--resamples", o->stats.resamples,
                  "Randomization-test draws over images (p-values, verdicts)")
      ->capture_default_str();
  cmd->add_option("--bootstrap", o->stats.bootstrap, "Bootstrap draws over images (intervals)")
      ->capture_default_str();
  cmd->add_option("--seed", o->stats.seed, "Bootstrap seed")->capture_default_str();
  cmd->add_option("--max-latency-ratio", o->max_latency_ratio,
                  "Fail when the run's median latency per object exceeds this multiple of the "
                  "baseline's (0 = report only; meaningful when both ran on the same machine)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", o->out, "Write regress.json and regress.md here (replaced atomically)");
  cmd->callback([o] { RunRegress(*o); });
}

}  // namespace rbpsim::app
