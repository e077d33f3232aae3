#pragma once
// Rigid transforms named target_from_source (style.md §1):
//   p_in_camera = camera_from_object * p_in_object = R * p_in_object + t.
// Box9D adds the metric size of the object's tight NOCS box.

#include <ostream>
#include <string>

#include "core/types.h"

namespace rbpsim {

/// Rigid transform x_in_target = R * x_in_source + t (R orthonormal, det +1; t in metres).
struct Pose {
  Mat3d R = Mat3d::Identity();
  Vec3d t = Vec3d::Zero();

  static Pose Identity() { return {}; }
  /// From a rotation (orthonormalized via SVD to absorb rounding) and translation.
  static Pose FromRt(const Mat3d& R, const Vec3d& t);

  Vec3d operator*(const Vec3d& p) const { return R * p + t; }
  Pose operator*(const Pose& other) const { return {R * other.R, R * other.t + t}; }
  /// Inverse(b_from_a) = a_from_b.
  Pose Inverse() const { return {R.transpose(), -R.transpose() * t}; }
  Mat4d Matrix() const;
  bool IsFinite() const { return R.allFinite() && t.allFinite(); }

  /// "Pose(R=[r00, r01, ..., r22], t=[tx, ty, tz])", R row-major.
  std::string ToString() const;
};

/// A 9-DoF object state: pose of the canonical (NOCS) frame in the camera and
/// the metric size (sx, sy, sz) of the tight canonical bounding box, in metres.
struct Box9D {
  Pose camera_from_object;
  Vec3d size = Vec3d::Ones();

  /// The 8 corners in the camera frame, {3,8}, in x-major sign order
  /// (+x+y+z, +x+y-z, +x-y+z, +x-y-z, -x+y+z, ...). This is not the order of
  /// NOCS get_3d_bbox; metrics that must match the official code use
  /// eval::NocsCorners.
  Eigen::Matrix<double, 3, 8> CornersInCamera() const;
  std::string ToString() const;
};

/// Rotation about a unit axis by angle (radians), right-handed.
Mat3d AxisAngle(const Vec3d& axis, double angle);
/// Geodesic angle between two rotations, radians in [0, pi] (acos argument clamped).
double RotationAngle(const Mat3d& a, const Mat3d& b);

std::ostream& operator<<(std::ostream& os, const Pose& pose);
std::ostream& operator<<(std::ostream& os, const Box9D& box);

}  // namespace rbpsim
