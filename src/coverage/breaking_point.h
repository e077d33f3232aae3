#pragma once
// Breaking points: the value of a condition factor at which an accuracy metric
// falls `drop` points below its value inside the training range, with a
// bootstrap confidence interval, found by adding frames near the crossing
// until the interval is tight enough.
//
// The factor is a parameter x: `inside` is a value inside the training
// support (the baseline), the search runs from there towards `end` (harsher).
// Frames are evaluated in batches; batch b of every value uses the same scene
// seed (common random numbers: the same layouts, shapes and cameras, only the
// factor differs), so differences between values are not blurred by scene
// variation. The metric of a value is the reported AP (eval::Summary's
// numbers, "10deg5cm", "IoU50", ...) over all its frames.
//
// Crossing: with target T = baseline - drop, walking outward from the baseline
// (harshness |x - inside|), the first value whose metric is <= T, linearly
// interpolated with the value before it. Its interval: percentile bootstrap,
// resampling the frames of each value (and of the baseline) independently with
// replacement and recomputing every metric and the crossing; a resample that
// never falls to its target counts as "beyond end". Independent resampling
// ignores the positive correlation the common seeds create, so the interval
// is conservative.
//
// Stopping rule (each round, after refitting):
//  * stop when the crossing is found, its interval is at most `tolerance` wide
//    and so are the two values that bracket it ("interval within tolerance");
//  * stop when the frames evaluated reach `max_frames` ("frame budget");
//  * no crossing: stop when the metric's lower bound at `end` is above T
//    ("no crossing up to end"), else add a batch at `end`;
//  * else add a batch to the two values that bracket the estimate, and a new
//    value at the estimate when the bracket is wider than tolerance / 2;
//  * the baseline gets a batch whenever it has fewer than the bracket's values.
// A categorical factor (family) has one harsh value: batches are added to both
// until the interval of the drop excludes `drop` or the budget is spent.

#include <functional>
#include <string>
#include <vector>

#include "eval/record.h"

namespace rbpsim::coverage {

struct BreakingAxis {
  std::string name;   ///< suite axis ("noise_level", ...)
  std::string label;  ///< for people, e.g. "lid_angle_deg (opening)"
  std::string unit;
  double inside = 0.0;                  ///< baseline value (inside the training support)
  double end = 1.0;                     ///< harshest value searched
  std::vector<double> grid;             ///< first values evaluated (harsher than inside)
  double tolerance = 0.1;               ///< interval width at which to stop (x units)
  bool categorical = false;             ///< two values: inside (0) and end (1)
  std::string inside_label, end_label;  ///< categorical: the names of the two values
};

struct BreakingOptions {
  std::string metric = "10deg5cm";  ///< one of eval::kReportedNames
  double drop = 10.0;               ///< points
  int batch = 32;                   ///< frames per batch
  int baseline_batches = 2;         ///< batches of the baseline before the search
  int max_frames = 640;             ///< per axis, baseline included
  int bootstrap = 1000;
  double confidence = 0.95;
  uint64_t seed = 1;   ///< the bootstrap's
  void Check() const;  ///< InputError naming the bad field
};

/// Records of batch `batch` (0, 1, ...) of frames at factor value `value`.
using BatchEvaluator = std::function<std::vector<eval::Record>(double value, int batch)>;

struct BreakingPoint {
  BreakingAxis axis;
  std::string metric;
  double drop = 0.0;
  struct Point {
    double value = 0.0;
    int frames = 0;
    int objects = 0;
    double metric = 0.0, lo = 0.0, hi = 0.0;  ///< percent, bootstrap interval
  };
  Point baseline;
  std::vector<Point> points;  ///< harsher values, by harshness
  double target = 0.0;        ///< baseline - drop
  bool found = false;         ///< the point estimate crosses the target within [inside, end]
  /// Crossing value and its interval (x units); lo/hi are +-inf (JSON null)
  /// when resamples never cross ("beyond end").
  double estimate = 0.0, lo = 0.0, hi = 0.0;
  /// The metric's drop from the baseline at the harshest value (categorical: the one harsh value).
  double drop_at_end = 0.0, drop_at_end_lo = 0.0, drop_at_end_hi = 0.0;
  struct Round {
    int frames = 0;
    double estimate = 0.0, lo = 0.0, hi = 0.0;
    bool found = false;
  };
  std::vector<Round> rounds;
  int frames = 0;
  std::string stop;  ///< which stopping rule ended the search
};

/// Runs the search (see the header comment). Deterministic for fixed records.
BreakingPoint FindBreakingPoint(const BreakingAxis& axis, const BreakingOptions& options,
                                const BatchEvaluator& evaluate);

/// Index of a reported metric name in eval::kReportedNames (InputError otherwise).
int ReportedMetricIndex(const std::string& name);

}  // namespace rbpsim::coverage
