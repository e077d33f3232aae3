#pragma once
// Domain matchers: a failing expectation prints both values and how far
// apart they are, not just "false" (COLMAP's EigenMatrixNear, style.md §9).
//
//   EXPECT_THAT(estimate, PoseNear(truth, /*max_rot_deg=*/1.0, /*max_trans_m=*/1e-3));
//   EXPECT_THAT(x_in_a, EigenNear(Vec3d(1, 2, 0), /*max_abs=*/1e-12));

#include <gmock/gmock.h>

#include <cmath>
#include <sstream>
#include <string>

#include "core/pose.h"

namespace rbpsim::testing {

/// An Eigen matrix or vector as text, rows on their own lines.
template <typename M>
std::string EigenString(const M& m) {
  std::ostringstream os;
  os << "[" << m.format(Eigen::IOFormat(Eigen::FullPrecision, 0, ", ", "; ")) << "]";
  return os.str();
}

/// Rotation within max_rot_deg (RotationAngle) and translation within
/// max_trans_m (Euclidean) of `expected`; a miss prints both differences and
/// the actual pose. RotationAngle resolves about 2e-6 deg near 0 (acos near
/// 1): for tighter checks compare R with EigenNear.
MATCHER_P3(PoseNear, expected, max_rot_deg, max_trans_m,
           std::string(negation ? "is not" : "is") + " within " +
               ::testing::PrintToString(max_rot_deg) + " deg and " +
               ::testing::PrintToString(max_trans_m) + " m of " + expected.ToString()) {
  const double rot_deg = RotationAngle(arg.R, expected.R) * 180.0 / M_PI;
  const double trans_m = (arg.t - expected.t).norm();
  *result_listener << "rotation differs by " << rot_deg << " deg, translation by " << trans_m
                   << " m: " << arg.ToString();
  return rot_deg <= max_rot_deg && trans_m <= max_trans_m;
}

/// Same shape as `expected` and every coefficient within max_abs of it; a
/// miss prints the largest difference, where it is, and the actual value.
MATCHER_P2(EigenNear, expected, max_abs,
           std::string(negation ? "is not" : "is") + " within " +
               ::testing::PrintToString(max_abs) + " of " + EigenString(expected)) {
  const auto a = arg.eval();
  const auto e = expected.eval();
  if (a.rows() != e.rows() || a.cols() != e.cols()) {
    *result_listener << "has shape " << a.rows() << "x" << a.cols() << ", expected " << e.rows()
                     << "x" << e.cols();
    return false;
  }
  Eigen::Index r = 0, c = 0;
  const double worst = (a - e).cwiseAbs().maxCoeff(&r, &c);
  *result_listener << "max |difference| " << worst << " at (" << r << ", " << c
                   << "): " << EigenString(a);
  return worst <= max_abs;
}

}  // namespace rbpsim::testing
