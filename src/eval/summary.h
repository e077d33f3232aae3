#pragma once
// eval::Summary: NOCS-style AP exactly as the official RBP-Pose evaluation
// computes it (evaluation/evaluate.py + eval_utils_cass.py compute_degree_cm_mAP
// with use_matches_for_pose=True, iou_pose_thres=0.1, the eval_precise grids),
// plus error statistics and counts. Differences from the official code, all
// documented where they happen:
//  * mAP is the mean over the classes present (with at least one ground-truth
//    object); the official code always averages all six (absent ones count 0).
//  * score ties are broken by record order (stable sort); numpy's argsort is not stable.
//  * the *_true metrics repeat the IoU matching with the exact oriented-box IoU.
//    Pose APs always use the pairs matched at legacy IoU 0.1, as published.
//
// Matching (per class, per image = (suite, frame)): predictions sorted by
// descending score each take the free ground truth of highest IoU, if that IoU is
// > threshold (IoUs are float32 as in the official code). Pose APs use only the
// predictions and ground truths matched at IoU 0.1; each prediction takes the free
// ground truth of lowest deg + cm with deg <= d and cm <= c.

#include <array>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/category.h"
#include "eval/average_precision.h"
#include "eval/record.h"

namespace rbpsim::eval {

struct SummaryOptions {
  /// IoU thresholds (fractions). Default: the precise grid 0, 0.01, ..., 1.
  std::vector<double> iou_thresholds;
  /// Rotation thresholds in degrees; 360 is appended as in the official code.
  /// Default: 0, 1, ..., 60.
  std::vector<double> degree_thresholds;
  /// Translation thresholds in cm; 100 is appended. Default: 0, 0.5, ..., 10.
  std::vector<double> shift_thresholds_cm;
  /// IoU threshold whose matches the pose APs use (must be in iou_thresholds).
  double iou_pose_threshold = 0.1;

  SummaryOptions();
  /// Throws InputError when a grid is empty, unsorted, or lacks 0.1/0.25/0.5/0.75.
  void Check() const;
};

/// mean / median / 90th percentile (numpy's linear interpolation); 0 when empty.
struct ErrorStats {
  int64_t count = 0;
  double mean = 0.0;
  double median = 0.0;
  double p90 = 0.0;
};
ErrorStats ComputeStats(std::vector<double> values);

/// Metrics of one class, or the mean over classes.
struct Metrics {
  int64_t num_objects = 0;      ///< ground-truth objects (records)
  int64_t num_predictions = 0;  ///< records with a prediction
  int64_t num_failures = 0;     ///< records without a prediction
  double failure_rate = 0.0;    ///< num_failures / num_objects

  // AP curves, fractions in [0, 1].
  std::vector<double> ap_iou_legacy;  ///< per options.iou_thresholds
  std::vector<double> ap_iou_true;    ///< per options.iou_thresholds
  std::vector<double> ap_degree;      ///< per degree threshold (+360), at 100 cm
  std::vector<double> ap_shift;       ///< per shift threshold (+100), at 360 deg

  // Reported numbers, percent (RBP-Pose evaluate.py's table, plus the _true IoUs).
  double iou25 = 0, iou50 = 0, iou75 = 0;
  double iou25_true = 0, iou50_true = 0, iou75_true = 0;
  double deg5_cm2 = 0, deg5_cm5 = 0, deg10_cm2 = 0, deg10_cm5 = 0, deg10_cm10 = 0;

  // Over records with a prediction (pooled over classes in the mean).
  ErrorStats rotation_deg, translation_cm, size_rel;
};

struct Summary {
  SummaryOptions options;
  std::map<Category, Metrics> per_class;  ///< classes present in the records
  /// APs and reported numbers averaged over per_class; counts summed; error
  /// statistics pooled over all records.
  Metrics mean;
};

/// Summarizes records (any number of images and classes).
Summary Summarize(const std::vector<Record>& records, const SummaryOptions& options = {});

/// One summary per value of factor `name` (records without it go to "").
std::map<std::string, Summary> SummarizeByFactor(const std::vector<Record>& records,
                                                 const std::string& name,
                                                 const SummaryOptions& options = {});

/// Sweep-cell key of a record: its factors as "k1=v1,k2=v2" (sorted by key),
/// leaving out the factors named in `ignore` (per-object values such as
/// "visib_fract" would make every object its own cell).
std::string CellKey(const Record& record, const std::set<std::string>& ignore = {});
/// One summary per sweep cell (CellKey).
std::map<std::string, Summary> SummarizeByCell(const std::vector<Record>& records,
                                               const SummaryOptions& options = {},
                                               const std::set<std::string>& ignore = {});

/// The reported numbers (percent) in metrics.json's order and with its names:
/// IoU25, IoU50, IoU75, IoU25_true, IoU50_true, IoU75_true, 5deg2cm, 5deg5cm,
/// 10deg2cm, 10deg5cm, 10deg10cm.
inline constexpr int kNumReported = 11;
extern const std::array<const char*, kNumReported> kReportedNames;
std::array<double, kNumReported> ReportedValues(const Metrics& metrics);

/// What one image (suite, frame) contributes to one class's reported APs once
/// its matching is done: ground-truth counts and, per prediction (descending
/// score), its score and whether it is a true positive for each reported AP.
/// Pose entries cover only the pairs matched at legacy IoU 0.1, as in Summarize.
struct ImageClassMatches {
  Category category = Category::kBottle;
  int64_t num_gt = 0;
  std::vector<double> scores;
  std::vector<uint8_t> iou_tp;  ///< per prediction, bit k: TP for IoU25, IoU50, .. IoU75_true
  int64_t pose_num_gt = 0;
  std::vector<double> pose_scores;
  std::vector<uint8_t> pose_tp;  ///< per prediction, bit k: TP for 5deg2cm, .. 10deg10cm
};
struct ImageMatches {
  std::string suite;
  int frame = -1;
  std::vector<ImageClassMatches> classes;  ///< classes present in the image, in category order
};

/// Matches every image once (the expensive part of Summarize), in Summarize's
/// order: suites by first appearance, frames ascending. With ReportedAps this
/// lets a bootstrap over images recompute the reported APs of many resamples
/// without redoing any IoU.
std::vector<ImageMatches> MatchImages(const std::vector<Record>& records,
                                      const SummaryOptions& options = {});

/// Recomputes the reported APs (percent, mean over the classes present) of
/// selections of `images` (indices; repeats count as distinct images, in the
/// order given), reusing its buffers: a bootstrap draw over ~50 images costs
/// microseconds. Calc({0, 1, ..., n-1}) on MatchImages(r) equals
/// ReportedValues(Summarize(r).mean) exactly. Not thread-safe; `images` must
/// outlive it.
class ReportedApCalculator {
 public:
  explicit ReportedApCalculator(const std::vector<ImageMatches>& images) : images_(images) {}
  std::array<double, kNumReported> operator()(const std::vector<int>& selection);

 private:
  struct Prediction {
    double score;
    int position;   // in the selection's concatenation: ties keep this order
    uint8_t flags;  // bit k: true positive for metric k of its family
  };
  struct Pool {
    int64_t num_gt = 0, pose_num_gt = 0;
    std::vector<Prediction> iou, pose;
  };
  // Adds weight * AP (percent) of each of the family's metrics to out[k].
  void FamilyAps(std::vector<Prediction>& predictions, int64_t num_gt, int num_metrics,
                 double weight, double* out);

  const std::vector<ImageMatches>& images_;
  std::array<Pool, kNumCategories> pools_;
  std::vector<uint8_t> flags_;
  ApScratch scratch_;
};

/// ReportedApCalculator(images)(selection), for one-off use.
std::array<double, kNumReported> ReportedAps(const std::vector<ImageMatches>& images,
                                             const std::vector<int>& selection);

}  // namespace rbpsim::eval
