#include "core/mesh.h"

#include <gtest/gtest.h>

#include <limits>

#include "core/error.h"

namespace rbpsim {
namespace {

TriangleMesh UnitTetrahedron() {
  TriangleMesh m;
  m.vertices = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, 0, 1)};
  m.faces = {Vec3i(0, 2, 1), Vec3i(0, 1, 3), Vec3i(0, 3, 2), Vec3i(1, 2, 3)};
  return m;
}

TEST(TriangleMesh, SignedVolumeOfOutwardTetrahedron) {
  EXPECT_NEAR(UnitTetrahedron().SignedVolume(), 1.0 / 6.0, 1e-9);
}

TEST(TriangleMesh, AppendOffsetsIndices) {
  TriangleMesh a = UnitTetrahedron();
  a.Append(UnitTetrahedron());
  EXPECT_EQ(a.NumVertices(), 8u);
  EXPECT_EQ(a.faces[4], Vec3i(4, 6, 5));
  EXPECT_NEAR(a.SignedVolume(), 2.0 / 6.0, 1e-9);
}

TEST(TriangleMesh, ValidateRejectsBadMeshes) {
  TriangleMesh empty;
  EXPECT_THROW(empty.Validate("x.obj"), InputError);
  TriangleMesh nan = UnitTetrahedron();
  nan.vertices[1].x() = std::numeric_limits<float>::quiet_NaN();
  try {
    nan.Validate("x.obj");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "x.obj: vertex 1 is not finite");
  }
  TriangleMesh bad_index = UnitTetrahedron();
  bad_index.faces[0] = Vec3i(0, 1, 9);
  EXPECT_THROW(bad_index.Validate("x.obj"), InputError);
  EXPECT_NO_THROW(UnitTetrahedron().Validate("x.obj"));
}

}  // namespace
}  // namespace rbpsim
