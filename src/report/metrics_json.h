#pragma once
// metrics.json, schema "rbpsim.metrics" version 1:
//   {"schema": "rbpsim.metrics", "schema_version": 1,
//    "run": {"suite", "seed", "estimator", "commit", "num_frames", "timing": {"<stage>_s": ..}},
//    "grids": {"iou": [...], "degree": [... 360], "shift_cm": [... 100]},
//    "overall": M, "per_class": {"bottle": M, ...},
//    "per_cell": {"<k1=v1,k2=v2>": {"factors": {...}, "overall": M, "per_class": {...}}}}
// where M = {"counts": {"objects", "predictions", "failures", "failure_rate"},
//            "percent": {"IoU25", "IoU50", "IoU75", "IoU25_true", "IoU50_true", "IoU75_true",
//                        "5deg2cm", "5deg5cm", "10deg2cm", "10deg5cm", "10deg10cm"},
//            "errors": {"rotation_deg" | "translation_cm" | "size_rel":
//                       {"count", "mean", "median", "p90"}},
//            "curves": {"ap_iou_legacy", "ap_iou_true", "ap_degree", "ap_shift"} (fractions;
//                       omitted in per_cell to keep the file small)}.
// "percent" metrics are NOCS-style APs (eval/summary.h); IoU* are the legacy NOCS
// IoU, IoU*_true the exact oriented-box IoU.

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/fs.h"
#include "eval/summary.h"

namespace rbpsim::report {

inline constexpr int kMetricsSchemaVersion = 1;

struct RunInfo {
  std::string suite;
  uint64_t seed = 0;
  std::string estimator;
  std::string commit;  ///< git commit of the binary or tree ("unknown" when not known)
  int num_frames = 0;
  std::map<std::string, double> timing;  ///< seconds per stage, e.g. "estimate_s"
};

nlohmann::json MetricsToJson(const eval::Metrics& metrics, bool with_curves = true);
nlohmann::json SummaryToJson(const eval::Summary& summary, bool with_curves = true);

/// Per-object factors left out of the sweep-cell key by default: they are
/// continuous per object (accuracy against them is a curve, not a cell).
inline const std::set<std::string> kPerObjectFactors = {"visib_fract"};

/// The whole metrics.json document: overall and per-class from `records`, and one
/// entry per sweep cell (eval::CellKey without `ignore`) when any record has factors.
nlohmann::json BuildMetricsJson(const std::vector<eval::Record>& records, const RunInfo& run,
                                const eval::SummaryOptions& options = {},
                                const std::set<std::string>& ignore = kPerObjectFactors);

/// Writes BuildMetricsJson(...) atomically, pretty-printed.
void WriteMetricsJson(const fs::path& path, const std::vector<eval::Record>& records,
                      const RunInfo& run, const eval::SummaryOptions& options = {},
                      const std::set<std::string>& ignore = kPerObjectFactors);

/// Reads a metrics.json; throws InputError naming the file when it is not valid
/// JSON or not schema "rbpsim.metrics" of a version this build reads.
nlohmann::json ReadMetricsJson(const fs::path& path);

}  // namespace rbpsim::report
