#pragma once
// Accuracy against coverage: each evaluated test object's own shape (the one
// in its frame, regenerated from the suite with scene::SampleScene) is
// compared with the training shapes, and its pass/fail at a metric's
// thresholds is related to that distance (trend.h).

#include <string>
#include <vector>

#include "coverage/shape_coverage.h"
#include "coverage/trend.h"
#include "eval/record.h"
#include "scene/suite.h"

namespace rbpsim::coverage {

inline constexpr uint64_t kObjectSurfaceKey = 0x0b1e'0001;

/// Whether a record passes a reported metric's thresholds as one object:
/// "XdegYcm": rotation <= X deg and translation <= Y cm; "IoUNN" / "IoUNN_true":
/// legacy / exact IoU >= NN %. No prediction fails. InputError for other names.
bool Passes(const eval::Record& record, const std::string& metric);

/// The shapes of `records`' objects, in record order, sampled as `options`
/// says (surface stream Rng::Derive(seed, {kObjectSurfaceKey, frame, instance})).
/// `imported`: the suite's ImportMeshes. InputError when a record's
/// (frame, instance) is not an object of the suite (a record of another suite).
std::vector<ShapeSample> RecordShapes(const scene::Suite& suite,
                                      const std::vector<shapes::ShapeInstance>& imported,
                                      const std::vector<eval::Record>& records, uint64_t seed,
                                      const SamplingOptions& options);

/// One (augmentation, category) of the accuracy study; category "all" pools.
struct AccuracyEntry {
  std::string aug, category;
  std::vector<double> chamfer;  ///< per detected object: CD to the nearest training shape
  std::vector<double> rotation_deg, translation_cm;
  std::vector<int> pass;
  std::vector<int64_t> frame;
  int undetected = 0;  ///< records without a prediction (left out of the trend)
  Trend trend;
};

struct AccuracyRun {
  std::string estimator, metric;
  int records = 0;
  TrendOptions trend_options;
  std::vector<AccuracyEntry> entries;
  double eval_s = 0.0, shapes_s = 0.0, search_s = 0.0;
};

}  // namespace rbpsim::coverage
