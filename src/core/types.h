#pragma once
// Eigen aliases shared by every module. Geometry that feeds metrics is double;
// bulk data (mesh vertices, point clouds, images) is float.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace rbpsim {

using Vec2d = Eigen::Vector2d;
using Vec3d = Eigen::Vector3d;
using Mat3d = Eigen::Matrix3d;
using Mat4d = Eigen::Matrix4d;
using Vec3f = Eigen::Vector3f;
using Vec3i = Eigen::Vector3i;
using Mat3f = Eigen::Matrix3f;

/// Row-major {N,3} float point array, the layout of point clouds everywhere.
using Points3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

}  // namespace rbpsim
