#include "renderer/primitive_meshes.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace rbpsim::renderer {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(PrimitiveMeshes, ClosedMeshesHaveTheirVolume) {
  EXPECT_NEAR(MakeUnitBox().SignedVolume(), 1.0, 1e-6);
  // Inscribed polygons: volume n/(2 pi) sin(2 pi/n) of the cylinder's.
  const int n = 64;
  const double cyl = kPi * 0.25 * n / (2 * kPi) * std::sin(2 * kPi / n);
  EXPECT_NEAR(MakeUnitCylinder(n, 3).SignedVolume(), cyl, 1e-5);
  EXPECT_NEAR(MakeUvSphere(1.0, 256, 128).SignedVolume(), 4.0 / 3.0 * kPi, 2e-3);
  EXPECT_EQ(MakeUnitCylinder(100, 49).NumFaces(), 10000u);
}

TEST(PrimitiveMeshes, NormalizeToNocsFrameGivesUnitDiagonal) {
  TriangleMesh m = MakeUnitBox();
  for (Vec3f& v : m.vertices) v = v.cwiseProduct(Vec3f(2, 3, 6)) + Vec3f(1, 1, 1);
  EXPECT_NEAR(NormalizeToNocsFrame(&m), 7.0, 1e-5);
  Vec3f lo, hi;
  m.Bounds(&lo, &hi);
  EXPECT_NEAR((hi - lo).norm(), 1.0, 1e-6);
  EXPECT_NEAR((hi + lo).norm(), 0.0, 1e-6);
  TriangleMesh point;
  point.vertices = {Vec3f::Zero()};
  EXPECT_THROW(NormalizeToNocsFrame(&point), InputError);
}

}  // namespace
}  // namespace rbpsim::renderer
