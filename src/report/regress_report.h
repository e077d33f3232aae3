#pragma once
// `rbpsim regress` files: reading two eval folders and checking that they can
// be paired, and the verdict table as text (stdout), Markdown (a CI comment)
// and JSON, schema "rbpsim.regress" version 1:
//   {"schema": "rbpsim.regress", "schema_version": 1, "failed": bool,
//    "baseline": {"dir", "suite", "seed", "estimator", "commit", "num_frames"},
//    "run": {...same...},
//    "options": {"confidence", "min_effect", "resamples", "bootstrap", "seed"},
//    "num_images", "num_objects",
//    "metrics": [{"name", "baseline", "run", "difference", "ci": [lo, hi],
//                 "p_worse", "p_better", "p_worse_holm", "p_better_holm",
//                 "objects_lost", "objects_gained", "p_mcnemar", "verdict"}],
//    "latency": {"baseline_ms_median", "run_ms_median", "max_ratio", "failed"} (ms or null),
//    "compare": "compare/index.html"}
// Percent for values, points for differences; "verdict" is "ok" | "FAIL" | "better".

#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/fs.h"
#include "eval/record.h"
#include "eval/regression.h"

namespace rbpsim::report {

struct EvalFolder {
  fs::path dir;
  nlohmann::json metrics;  ///< metrics.json
  std::vector<eval::Record> records;
};

/// Reads DIR/metrics.json and DIR/records.jsonl; InputError naming the file.
EvalFolder ReadEvalFolder(const fs::path& dir);

/// Throws InputError naming what differs (suite, seed, number of frames, the
/// set of frames, or the objects themselves: eval::CheckPaired).
void CheckComparable(const EvalFolder& baseline, const EvalFolder& run);

/// Fixed-width table for the terminal, one row per metric, then the verdict line.
std::string RegressionText(const eval::RegressionResult& result, const EvalFolder& baseline,
                           const EvalFolder& run);
std::string RegressionMarkdown(const eval::RegressionResult& result, const EvalFolder& baseline,
                               const EvalFolder& run);
nlohmann::json RegressionJson(const eval::RegressionResult& result, const EvalFolder& baseline,
                              const EvalFolder& run);

/// Median estimator latency per object of both runs (records' latency_ms). Not
/// gated by default: the committed baseline's timings come from another host
/// and load, so a ratio means something only when both runs were timed on the
/// same machine; `max_ratio` > 0 fails when run > max_ratio x baseline.
struct LatencyCheck {
  double baseline_ms = std::numeric_limits<double>::quiet_NaN();  ///< NaN: not recorded
  double run_ms = std::numeric_limits<double>::quiet_NaN();
  double max_ratio = 0.0;  ///< 0 = informational
  bool failed() const;
  std::string Text() const;  ///< one line
};
LatencyCheck CheckLatency(const EvalFolder& baseline, const EvalFolder& run, double max_ratio);

/// Writes regress.json (+ "latency" and "compare": "compare/index.html"),
/// regress.md (linking the comparison) and compare/ (report/compare_report.h:
/// the two runs side by side with 95 % intervals) into `out` (replaced
/// atomically; an existing folder must hold regress.json or be empty).
void WriteRegression(const fs::path& out, const eval::RegressionResult& result,
                     const EvalFolder& baseline, const EvalFolder& run,
                     const LatencyCheck& latency = {});

}  // namespace rbpsim::report
