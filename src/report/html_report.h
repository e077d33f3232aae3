#pragma once
// index.html of an eval run folder: one self-contained file (inline CSS and
// inline SVG, no scripts, no network) with
//  * the run header (suite, seed, estimator, commit, counts, timing),
//  * the overall and per-class metrics table (legacy and exact IoU APs, pose APs,
//    failure rate) and the error statistics table; with records, every AP
//    carries its 95 % bootstrap interval over frames, every failure rate its
//    Wilson interval, and the sweep plots draw them (band: class mean, bars: classes),
//  * per sweep axis (metrics.json "per_cell"), accuracy against the factor: one
//    line per class and the class mean, one <svg> per axis,
//  * the AP-versus-threshold curves of the overall metrics ("curves"),
//  * from records.jsonl when given: CDFs of rotation and translation error per
//    class and the failure reasons,
//  * from examples.json when given: the example frames (depth with the boxes)
//    and a table of the worst objects linking to them.
// Every string from the files is escaped. The output depends only on the inputs
// (no clock), so a report can be compared byte for byte.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "core/fs.h"
#include "eval/record.h"
#include "report/examples_doc.h"

namespace rbpsim::report {

struct HtmlReportOptions {
  /// "percent" keys of metrics.json plotted against each sweep axis, one panel each.
  std::vector<std::string> sweep_metrics = {"IoU50", "5deg5cm", "10deg10cm"};
  /// Upper end of the error CDF x axes; 0 = from the data (98th percentile).
  double rotation_cdf_max_deg = 0.0;
  double translation_cdf_max_cm = 0.0;
  /// Bootstrap draws of the 95 % intervals (over frames, eval/bootstrap_ci.h).
  int bootstrap_draws = 1000;

  /// Throws InputError for an unknown metric name, no metric or a negative range.
  void Check() const;
};

/// The HTML page. `metrics` is a parsed metrics.json (schema rbpsim.metrics v1);
/// `source` names it in error messages. `records` may be null or empty (no
/// distributions). Throws InputError "source: path.to.field: what" when a field
/// the report needs is missing or of the wrong type.
/// `examples` (may be null or empty): example frames (examples.json) shown in a
/// gallery and linked from the worst-objects table.
std::string BuildHtmlReport(const nlohmann::json& metrics, const std::string& source,
                            const std::vector<eval::Record>* records,
                            const HtmlReportOptions& options = {},
                            const std::vector<ExampleRef>* examples = nullptr);

/// The pages' shared style sheet (also used by train_report.h).
std::string_view ReportCss();

/// Reads run_dir/metrics.json (required), run_dir/records.jsonl (optional:
/// when absent the page says so and has no distributions or intervals) and
/// run_dir/examples.json (optional; its images are linked by relative path,
/// so `out` should sit in run_dir) and writes the page to
/// `out` atomically. Missing or malformed files throw InputError naming the file.
void WriteHtmlReport(const fs::path& run_dir, const fs::path& out,
                     const HtmlReportOptions& options = {});

}  // namespace rbpsim::report
