#include "core/pose.h"

#include <fmt/format.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace rbpsim {

Pose Pose::FromRt(const Mat3d& R, const Vec3d& t) {
  Eigen::JacobiSVD<Mat3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3d D = Mat3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return {svd.matrixU() * D * svd.matrixV().transpose(), t};
}

Mat4d Pose::Matrix() const {
  Mat4d m = Mat4d::Identity();
  m.topLeftCorner<3, 3>() = R;
  m.topRightCorner<3, 1>() = t;
  return m;
}

std::string Pose::ToString() const {
  return fmt::format("Pose(R=[{}, {}, {}, {}, {}, {}, {}, {}, {}], t=[{}, {}, {}])", R(0, 0),
                     R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2), t.x(),
                     t.y(), t.z());
}

Eigen::Matrix<double, 3, 8> Box9D::CornersInCamera() const {
  Eigen::Matrix<double, 3, 8> corners;
  int k = 0;
  for (double sx : {1.0, -1.0})
    for (double sy : {1.0, -1.0})
      for (double sz : {1.0, -1.0})
        corners.col(k++) = camera_from_object *
                           Vec3d(0.5 * sx * size.x(), 0.5 * sy * size.y(), 0.5 * sz * size.z());
  return corners;
}

std::string Box9D::ToString() const {
  return fmt::format("Box9D({}, s=[{}, {}, {}])", camera_from_object.ToString(), size.x(), size.y(),
                     size.z());
}

Mat3d AxisAngle(const Vec3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

double RotationAngle(const Mat3d& a, const Mat3d& b) {
  const double c = ((a * b.transpose()).trace() - 1.0) / 2.0;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

std::ostream& operator<<(std::ostream& os, const Pose& pose) { return os << pose.ToString(); }
std::ostream& operator<<(std::ostream& os, const Box9D& box) { return os << box.ToString(); }

}  // namespace rbpsim
