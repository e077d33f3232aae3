#pragma once
// Vectors of random draws in one fixed order, whatever the compiler.

#include <Eigen/Core>

namespace rbpsim {

/// A vector of N draws of `draw()`, the last component drawn first. Written as
/// `Vec3d(rng.Normal(), rng.Normal(), rng.Normal())` the order of the draws is
/// the compiler's: C++ leaves the evaluation order of a call's arguments
/// unspecified, and GCC takes them right to left where clang takes them left
/// to right, so a clang build drew other numbers (baselines/icp_test got other
/// test cases under clang, issue 16). Last first is GCC's order, so every
/// figure made by a GCC build keeps its numbers.
template <int N, typename Draw>
Eigen::Matrix<double, N, 1> DrawVector(Draw&& draw) {
  Eigen::Matrix<double, N, 1> v;
  for (int k = N - 1; k >= 0; --k) v[k] = draw();
  return v;
}

}  // namespace rbpsim
