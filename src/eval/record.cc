#include "eval/record.h"

#include <cmath>

#include "core/error.h"
#include "eval/box_iou.h"
#include "eval/pose_error.h"

namespace rbpsim::eval {

bool Record::y_symmetric() const { return UsesYSymmetry(category, handle_visible); }

ObjectErrors ComputeErrors(const Box9D& pred, const Box9D& gt, Category category,
                           bool handle_visible) {
  const bool symmetric = UsesYSymmetry(category, handle_visible);
  ObjectErrors e;
  e.rotation_deg = RotationErrorDeg(pred.camera_from_object.R, gt.camera_from_object.R, symmetric);
  e.translation_cm = TranslationErrorCm(pred.camera_from_object.t, gt.camera_from_object.t);
  e.size_rel = RelativeSizeError(pred.size, gt.size);
  e.iou_legacy = LegacyNocsIou(pred, gt, symmetric);
  e.iou_true = TrueIou(pred, gt, symmetric);
  return e;
}

Record MakeRecord(const std::string& suite, const ObjectSample& sample,
                  const PoseEstimate& estimate) {
  RBPSIM_CHECK(sample.gt.has_value());
  Record r;
  r.suite = suite;
  r.frame = sample.frame;
  r.instance = sample.instance;
  r.category = sample.category;
  r.gt = *sample.gt;
  r.handle_visible = sample.handle_visible;
  r.factors = sample.factors;
  r.score = estimate.score;
  r.latency_ms = estimate.latency_ms;
  const bool finite = estimate.box.camera_from_object.IsFinite() && estimate.box.size.allFinite() &&
                      std::isfinite(estimate.score);
  if (estimate.ok && finite) {
    r.has_prediction = true;
    r.pred = estimate.box;
    r.errors = ComputeErrors(r.pred, r.gt, r.category, r.handle_visible);
  } else {
    r.failure = estimate.ok ? "non-finite estimate"
                            : (estimate.failure.empty() ? "no estimate" : estimate.failure);
  }
  return r;
}

}  // namespace rbpsim::eval
