#pragma once
// coverage.json (schema "rbpsim.coverage", version 2; src/coverage/README.md
// documents every field) and the self-contained coverage.html (inline CSS and
// SVG from src/report, no scripts). Both depend only on the run, not the clock
// (timings live in coverage.json's "timing_s" and are left out of the page).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "coverage/accuracy.h"
#include "coverage/breaking_point.h"
#include "coverage/conditions.h"
#include "coverage/shape_coverage.h"

namespace rbpsim::coverage {

inline constexpr const char* kSchema = "rbpsim.coverage";
inline constexpr int kSchemaVersion = 2;

/// One (augmentation, category, test shape group) comparison.
struct ShapeEntry {
  std::string aug;
  std::string group_key, group_label;
  std::vector<std::string> cells;
  CategoryCoverage result;
};

struct AugmentationConditions {
  std::string aug;
  std::vector<FactorCoverage> factors;
};

/// A test shape beside its nearest training shape, rendered (preview.h).
struct ExamplePair {
  std::string aug, category, group_label, why;  ///< why: "worst covered", "median"
  int test_index = 0, reference_index = 0;
  double chamfer = 0.0;
  std::string test_png, reference_png;  ///< data: URIs
};

struct CoverageRun {
  std::string train_suite, test_suite;
  uint64_t seed = 0;
  int references = 0;       ///< K per category and augmentation
  int tests_per_group = 0;  ///< M per category and group (imported meshes: their count)
  SamplingOptions sampling;
  std::vector<ShapeEntry> shapes;
  std::vector<AugmentationConditions> conditions;
  std::vector<ExamplePair> examples;
  std::optional<AccuracyRun> accuracy;         ///< with --estimator
  std::vector<BreakingPoint> breaking_points;  ///< with --axis
  std::string estimator;                       ///< for breaking points
  nlohmann::json timing_s = nlohmann::json::object();
};

/// Curve thresholds: CD (NOCS units), box ratio, lid gap (deg).
std::vector<double> ChamferThresholds();
std::vector<double> BoxRatioThresholds();
std::vector<double> LidGapThresholds();

nlohmann::json CoverageJson(const CoverageRun& run);
/// The page from a coverage.json document (so a page can be rebuilt from the file).
std::string CoverageHtml(const nlohmann::json& doc);

}  // namespace rbpsim::coverage
