#pragma once
// 3D IoU of two 9-DoF boxes, two ways that are never mixed:
//
//  * LegacyNocsIou: exactly what the NOCS lineage computes (hughw19/NOCS_CVPR2019
//    utils.py, SPD lib/utils.py, RBP-Pose evaluation/eval_utils_cass.py
//    compute_3d_iou_new). Its `asymmetric_3d_iou` takes np.amax/amin(axis=0) of
//    the [3, 8] corner array, i.e. for each corner the max/min over its x, y, z
//    coordinates, not per-axis extents, and multiplies the 8 resulting
//    "interval" overlaps. It is not a geometric IoU (it even depends on where
//    the boxes are in the camera frame), but published numbers use it
//    (formats_and_sensors.md §4, hughw19/NOCS_CVPR2019#47).
//  * TrueIou: the volume IoU of the two oriented boxes, computed exactly by
//    clipping one box (a convex polyhedron) with the other's 6 half-spaces.
//
// For an object with continuous symmetry about y (bottle, bowl, can, mug with
// handle invisible) both take the best over the prediction rotated about its own
// y axis by 2*pi*i/20, i < 20, as the official code does.

#include "core/pose.h"

namespace rbpsim::eval {

/// Number of y rotations tried for y-symmetric objects (official: n = 20).
inline constexpr int kNumSymmetryRotations = 20;

/// The 8 corners {3,8} in the camera frame in NOCS get_3d_bbox order:
/// (+x+y+z), (+x+y-z), (-x+y+z), (-x+y-z), (+x-y+z), (+x-y-z), (-x-y+z), (-x-y-z).
Eigen::Matrix<double, 3, 8> NocsCorners(const Box9D& box);

/// Official asymmetric_3d_iou(pred, gt) with no symmetry search. In [0, 1].
double LegacyNocsIouAsymmetric(const Box9D& pred, const Box9D& gt);
/// Exact volume of the intersection of two oriented boxes, m^3.
double IntersectionVolume(const Box9D& a, const Box9D& b);
/// Exact IoU of two oriented boxes, in [0, 1].
double TrueIouAsymmetric(const Box9D& pred, const Box9D& gt);

/// Legacy NOCS IoU with the official symmetry handling: when `y_symmetric`, the
/// best over the prediction rotated about its y axis (prediction * Ry(2*pi*i/20)).
double LegacyNocsIou(const Box9D& pred, const Box9D& gt, bool y_symmetric);
/// True oriented-box IoU with the same symmetry handling as LegacyNocsIou.
double TrueIou(const Box9D& pred, const Box9D& gt, bool y_symmetric);

/// Rotation about the y axis by `angle` radians (the official y_rotation_matrix).
Mat3d RotationY(double angle);

}  // namespace rbpsim::eval
