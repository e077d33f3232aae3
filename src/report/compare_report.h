#pragma once
// `rbpsim report --compare A B [...] --out DIR`: eval runs side by side
// (RBP-Pose against icp, a run against its baseline, two checkpoints). The
// first run is the reference; every figure of every run carries its 95 %
// interval, and each other run gets its difference from the reference with an
// interval:
//  * runs of the same objects (eval::CheckPaired passes): the paired bootstrap
//    over images and the paired randomization p (two-sided) of regression.h;
//  * other runs (another suite or seed): independent bootstraps over each run's
//    images, the interval of the difference of the draws, no p-value;
//  * failure rates: Wilson per run, Newcombe's hybrid score interval (method 10)
//    for the difference.
// DIR/index.html (self-contained) and DIR/compare.json, schema
// "rbpsim.compare" v1: {"runs": [{"dir", "label", "suite", "seed", "estimator",
// "objects", "failures", "latency_ms_median"}], "metrics": [{"name", "values":
// [{"value", "ci": [lo, hi]}], "differences": [null, {"difference", "ci",
// "p" | null, "paired"}]}]} (percent, points).

#include <string>
#include <vector>

#include "core/fs.h"
#include "report/regress_report.h"

namespace rbpsim::report {

struct CompareOptions {
  double confidence = 0.95;
  int bootstrap = 2000;  ///< draws of each interval
  int resamples = 2000;  ///< randomization draws (paired p-values)
  uint64_t seed = 1;
  void Check() const;
};

struct CompareResult {
  nlohmann::json json;  ///< compare.json
  std::string html;     ///< index.html
};

/// At least two runs. Deterministic for given options. The page links each run's
/// index.html relative to `out_dir` (the folder it will be written to).
CompareResult CompareEvalFolders(const std::vector<EvalFolder>& runs,
                                 const CompareOptions& options = {}, const fs::path& out_dir = ".");

/// Reads the folders (ReadEvalFolder), compares them and writes out/index.html and
/// out/compare.json, replacing `out` atomically (an existing folder must hold
/// compare.json or be empty).
void WriteCompareReport(const std::vector<fs::path>& dirs, const fs::path& out,
                        const CompareOptions& options = {});
void WriteCompareReport(const std::vector<EvalFolder>& runs, const fs::path& out,
                        const CompareOptions& options = {});

}  // namespace rbpsim::report
