#include "pose/rotation.h"

#include <algorithm>
#include <cmath>

#include "core/pose.h"

namespace rbpsim::pose {

AxisPair VerticalAxes(double c_y, double c_x, const Vec3d& y, const Vec3d& x) {
  Vec3d axis = y.cross(x);
  axis /= axis.norm() + 1e-8;  // as rot_utils.py: a zero axis leaves both vectors unchanged
  const double theta = std::acos(std::clamp(y.dot(x), -1.0, 1.0));
  const double excess = theta - M_PI / 2;
  const double theta_x = c_y / (c_y + c_x) * excess;
  const double theta_y = c_x / (c_y + c_x) * excess;
  // Rodrigues rotation with a possibly zero axis (AxisAngle would normalise it).
  auto rotate = [&axis](const Vec3d& v, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    return Vec3d(v * c + axis.cross(v) * s + axis * axis.dot(v) * (1 - c));
  };
  return {rotate(y, theta_y), rotate(x, -theta_x)};
}

Mat3d RotationYFirst(const Vec3d& y_in, const Vec3d& x_in) {
  const Vec3d y = y_in.normalized();
  const Vec3d z = x_in.cross(y).normalized();
  const Vec3d x = y.cross(z);
  Mat3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

Mat3d RotationFromAxes(const Vec3d& green, const Vec3d& red, double f_green, double f_red,
                       bool y_symmetric) {
  const AxisPair axes = VerticalAxes(f_green, y_symmetric ? 0.0 : f_red, green, red);
  return RotationYFirst(axes.y, axes.x);
}

}  // namespace rbpsim::pose
