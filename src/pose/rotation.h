#pragma once
// Confidence-weighted orthogonalisation of the two predicted plane normals
// (RBP-Pose, ECCV 2022, Sec. 3.2, after GPV-Pose; rbp_pose_reference.md §1.2;
// official tools/rot_utils.py get_vertical_rot_vec + get_rot_mat_y_first).
//
// Both unit vectors turn about axis = normalize(y × x) until they are
// perpendicular; the more confident one moves less:
//   θ = acos(y·x),  θ_y = c_x/(c_y+c_x)·(θ − π/2),  θ_x = c_y/(c_y+c_x)·(θ − π/2)
//   y' = Rot(axis, θ_y)·y,  x' = Rot(axis, −θ_x)·x
//   R = [x'', y, z] with y = norm(y'), z = norm(x' × y), x'' = y × z.
// Symmetric objects pass c_x = 0, so y stays fixed.

#include "core/types.h"

namespace rbpsim::pose {

struct AxisPair {
  Vec3d y;  ///< corrected green vector (object y axis in the camera frame)
  Vec3d x;  ///< corrected red vector (object x axis)
};

/// get_vertical_rot_vec(c_y, c_x, y, x). y and x should be unit vectors; the
/// acos argument is clamped to [-1, 1] (the official code leaves it unclamped
/// and returns NaN for |y·x| > 1 by rounding).
AxisPair VerticalAxes(double c_y, double c_x, const Vec3d& y, const Vec3d& x);

/// get_rot_mat_y_first(y, x): columns (x'', y, z), orthonormal with det +1.
Mat3d RotationYFirst(const Vec3d& y, const Vec3d& x);

/// The full post-processing of geom_utils.generate_RT(mode="vec"):
/// c_x = 0 when `y_symmetric`, so the green axis is kept.
Mat3d RotationFromAxes(const Vec3d& green, const Vec3d& red, double f_green, double f_red,
                       bool y_symmetric);

}  // namespace rbpsim::pose
