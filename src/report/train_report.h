#pragma once
// The page and the summary table of a `rbpsim train` run folder: loss and
// validation-error curves from its log.csv (pose/trainer.h writes one row per
// step; core/train_log.h has the columns: iter, lr, total, every weighted loss
// term, timing columns ending in "_s", and val_rot_deg / val_trans_cm /
// val_size_cm every val_every steps).
// One self-contained HTML file (inline CSS and SVG, no scripts); its content
// depends only on the folder's files.

#include <cstdint>
#include <string>
#include <vector>

#include "core/fs.h"

namespace rbpsim::report {

/// log.csv as numbers; empty cells are NaN.
struct TrainLog {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;  ///< rows[i][column]
  /// Column index, or -1.
  int Column(const std::string& name) const;
  /// The column as a vector (all NaN when absent).
  std::vector<double> Values(const std::string& name) const;
};

/// Throws InputError naming the file (and line) when it is missing, has no
/// `iter` / `total` columns, a row of the wrong width or a cell that is not a number.
TrainLog ReadTrainLog(const fs::path& csv);

/// One line of the summary table: a window of consecutive steps.
struct TrainWindow {
  int64_t first_iter = 0, last_iter = 0;
  double mean_total = 0;     ///< mean loss over the window's steps
  double median_step_s = 0;  ///< median step time
  double elapsed_s = 0;      ///< wall time at the window's last step (NaN if not logged)
  double val_rot_deg = 0;    ///< the window's last validation (NaN if none)
  double val_trans_cm = 0, val_size_cm = 0;
};

/// Windows of `window` steps (the last one may be shorter); window >= 1.
std::vector<TrainWindow> SummariseTrainLog(const TrainLog& log, int64_t window);

/// The windows as a Markdown table (for notes and the terminal).
std::string TrainSummaryMarkdown(const std::vector<TrainWindow>& windows);

/// The HTML page. `title` heads it; `options_json` (options.json, may be empty)
/// is shown verbatim (escaped).
std::string BuildTrainReport(const TrainLog& log, const std::string& title,
                             const std::string& options_json, int64_t window);

/// Reads run_dir/log.csv (+ options.json when present) and writes the page to
/// `out` atomically. Returns the summary windows.
std::vector<TrainWindow> WriteTrainReport(const fs::path& run_dir, const fs::path& out,
                                          int64_t window);

}  // namespace rbpsim::report
