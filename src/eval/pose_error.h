#pragma once
// Per-object pose errors as the official evaluation defines them
// (RBP-Pose evaluation/eval_utils_cass.py compute_RT_degree_cm_symmetry, which is
// NOCS utils.py compute_RT_degree_cm_symmetry restricted to the six classes).

#include "core/category.h"
#include "core/pose.h"

namespace rbpsim::eval {

/// True when the metrics treat the object as symmetric about its y axis: bottle,
/// bowl and can always, a mug when its handle is not visible.
bool UsesYSymmetry(Category category, bool handle_visible);

/// Rotation error in degrees, in [0, 180]. With `y_symmetric` it is the angle
/// between the two y axes, otherwise the geodesic angle acos((tr(R1 R2^T) - 1)/2).
/// Both rotations are first divided by cbrt(det) as the official code does, so a
/// scaled rotation (sR) is accepted.
///
/// Difference from the official code: the acos argument is clamped to [-1, 1].
/// The official code does not clamp; when rounding pushes the cosine past 1 (for
/// near-identical rotations) it gets NaN, and because its threshold test is
/// `if err > thr: continue`, a NaN passes every threshold, just like the 0 that
/// the clamp gives. The two differ only in tie order of the deg+cm sort, where
/// numpy puts NaN last.
double RotationErrorDeg(const Mat3d& pred, const Mat3d& gt, bool y_symmetric);

/// Translation error ||t_pred - t_gt|| in centimetres.
double TranslationErrorCm(const Vec3d& pred, const Vec3d& gt);

/// Per-axis relative size error |s_pred - s_gt| / s_gt (dimensionless).
Vec3d RelativeSizeError(const Vec3d& pred, const Vec3d& gt);

}  // namespace rbpsim::eval
