#pragma once
// eval::Record: everything known about one ground-truth object after an
// estimator ran on it. Records are what summaries, reports and regression gates
// consume; they are plain data (written to records.jsonl / records.csv by report).

#include <limits>
#include <map>
#include <string>

#include "core/category.h"
#include "core/object_sample.h"
#include "core/pose.h"

namespace rbpsim::eval {

/// Errors of a prediction against its own ground truth. Symmetry follows
/// UsesYSymmetry(category, handle_visible).
struct ObjectErrors {
  double rotation_deg = 0.0;       ///< [0, 180], y-axis angle for y-symmetric objects
  double translation_cm = 0.0;     ///< ||t_pred - t_gt|| * 100
  Vec3d size_rel = Vec3d::Zero();  ///< per axis |s_pred - s_gt| / s_gt
  double iou_legacy = 0.0;         ///< LegacyNocsIou (official NOCS quirk)
  double iou_true = 0.0;           ///< TrueIou (exact oriented-box IoU)

  /// Mean of the three per-axis relative size errors.
  double SizeRelMean() const { return size_rel.mean(); }
};

struct Record {
  std::string suite;  ///< suite or dataset name; (suite, frame) identifies an image
  int frame = -1;
  int instance = -1;
  Category category = Category::kBottle;
  double score = 0.0;  ///< ranking score of the prediction (AP sorts by it)
  Box9D gt;            ///< ground truth: camera_from_object (m) and metric size (m)
  bool has_prediction = false;
  Box9D pred;                  ///< valid when has_prediction
  std::string failure;         ///< why there is no prediction (empty when has_prediction)
  bool handle_visible = true;  ///< mugs: is the handle visible in this view
  std::map<std::string, std::string> factors;  ///< sweep-cell factor values
  ObjectErrors errors;                         ///< valid when has_prediction
  /// Estimator wall time for this object (ms); NaN when the object never reached
  /// the estimator (not detected) or the file predates the field. The one field
  /// that differs between two runs of the same suite.
  double latency_ms = std::numeric_limits<double>::quiet_NaN();

  bool y_symmetric() const;
};

/// Errors of `pred` against `gt` for an object of `category`.
ObjectErrors ComputeErrors(const Box9D& pred, const Box9D& gt, Category category,
                           bool handle_visible);

/// A record from an evaluated sample (which must carry ground truth) and the
/// estimator's output for it. A non-finite estimate becomes a failure.
Record MakeRecord(const std::string& suite, const ObjectSample& sample,
                  const PoseEstimate& estimate);

}  // namespace rbpsim::eval
