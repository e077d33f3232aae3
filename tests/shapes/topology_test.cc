#include <gtest/gtest.h>

#include "core/error.h"
#include "shapes/generate.h"
#include "shapes/mesh_builder.h"
#include "shapes/mesh_topology.h"

namespace rbpsim::shapes {
namespace {

TriangleMesh Tetra(const Vec3f& offset = Vec3f::Zero()) {
  TriangleMesh m;
  m.vertices = {Vec3f(0, 0, 0) + offset, Vec3f(1, 0, 0) + offset, Vec3f(0, 1, 0) + offset,
                Vec3f(0, 0, 1) + offset};
  m.faces = {Vec3i(0, 2, 1), Vec3i(0, 1, 3), Vec3i(0, 3, 2), Vec3i(1, 2, 3)};
  return m;
}

TEST(Topology, ClosedTetrahedronPasses) {
  const TopologyReport r = AnalyzeTopology(Tetra());
  EXPECT_TRUE(r.ClosedOutward());
  EXPECT_EQ(r.num_edges, 6);
  ASSERT_EQ(r.shell_volumes.size(), 1u);
  EXPECT_NEAR(r.shell_volumes[0], 1.0 / 6.0, 1e-9);
}

TEST(Topology, DetectsHolesFlipsAndInvertedShells) {
  TriangleMesh open = Tetra();
  open.faces.pop_back();
  EXPECT_EQ(AnalyzeTopology(open).open_or_nonmanifold_edges, 3);
  EXPECT_FALSE(AnalyzeTopology(open).ClosedManifold());

  TriangleMesh flipped = Tetra();
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  EXPECT_EQ(AnalyzeTopology(flipped).inconsistent_edges, 3);

  TriangleMesh inverted = Tetra();
  for (Vec3i& f : inverted.faces) std::swap(f[1], f[2]);
  const TopologyReport r = AnalyzeTopology(inverted);
  EXPECT_TRUE(r.ClosedManifold());
  EXPECT_FALSE(r.ClosedOutward());

  // Two shells, one inverted: the whole mesh is rejected though the sum is 0.
  TriangleMesh two = Tetra();
  two.Append(inverted);
  EXPECT_EQ(AnalyzeTopology(two).shell_volumes.size(), 2u);
  EXPECT_FALSE(AnalyzeTopology(two).ClosedOutward());

  TriangleMesh degenerate = Tetra();
  degenerate.faces.emplace_back(0, 0, 1);
  EXPECT_EQ(AnalyzeTopology(degenerate).degenerate_faces, 1);
}

TEST(Topology, DetectsNonManifoldVertex) {
  // Two tetrahedra sharing only vertex 0: every edge is fine, the vertex is not.
  TriangleMesh m = Tetra();
  TriangleMesh other = Tetra();
  for (Vec3f& v : other.vertices) v = -v;
  m.Append(other);
  for (Vec3i& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      if (f[k] == 4) f[k] = 0;
    }
  }
  const TopologyReport r = AnalyzeTopology(m);
  EXPECT_EQ(r.open_or_nonmanifold_edges, 0);
  EXPECT_EQ(r.nonmanifold_vertices, 1);
}

TEST(Topology, MultiPartInstancesHaveOneShellPerPart) {
  Rng rng(1);
  int shells = 0;
  FaceShells(Generate(Category::kMug, Family::kTrain, rng).mesh, &shells);
  EXPECT_EQ(shells, 2);  // cup + handle
  FaceShells(Generate(Category::kCamera, Family::kTrain, rng).mesh, &shells);
  EXPECT_EQ(shells, 5);  // body, lens, grip, viewfinder, button
  FaceShells(Generate(Category::kBottle, Family::kTrain, rng).mesh, &shells);
  EXPECT_EQ(shells, 1);
}

// Two unit cubes (12 triangles each) built by the generators' box builder;
// `offset` moves the second one.
TriangleMesh TwoCubes(const Vec3d& offset) {
  internal::BuiltMesh b;
  internal::AddBox(Vec3d::Zero(), Vec3d::Ones(), Vec3i::Ones(), 0, &b);
  internal::AddBox(offset, offset + Vec3d::Ones(), Vec3i::Ones(), 1, &b);
  TriangleMesh m;
  for (const Vec3d& v : b.vertices) m.vertices.push_back(v.cast<float>());
  m.faces = b.faces;
  return m;
}

TEST(Topology, CoincidentFacesOfDifferentShells) {
  // Cubes sharing the face x = 1 (opposite orientations): at least the
  // triangles with the same diagonal coincide.
  EXPECT_GE(CountCoincidentFacePairs(TwoCubes(Vec3d(1, 0, 0))), 2);
  // Shifted half a side along y as well: the shared faces still overlap.
  EXPECT_GT(CountCoincidentFacePairs(TwoCubes(Vec3d(1, 0.5, 0))), 0);
  // Same orientation: the second cube's x = 0 face on the first's, sunk
  // half into it (the grip-on-body case).
  EXPECT_GT(CountCoincidentFacePairs(TwoCubes(Vec3d(0, 0.5, 0.5))), 0);
  // Apart by 1e-3, touching along an edge only, or at a corner: none.
  EXPECT_EQ(CountCoincidentFacePairs(TwoCubes(Vec3d(1.001, 0, 0))), 0);
  EXPECT_EQ(CountCoincidentFacePairs(TwoCubes(Vec3d(1, 1, 0))), 0);
  EXPECT_EQ(CountCoincidentFacePairs(TwoCubes(Vec3d(1, 1, 1))), 0);
  // Faces of one closed shell never count (a single cube's coplanar halves).
  TriangleMesh one = TwoCubes(Vec3d(5, 5, 5));
  one.faces.resize(12);
  EXPECT_EQ(CountCoincidentFacePairs(one), 0);
}

TEST(Topology, NormalizeToNocs) {
  TriangleMesh m = Tetra(Vec3f(2, 3, 4));
  Vec3d centre;
  double diag;
  NormalizeToNocs(&m, "tetra", &centre, &diag);
  EXPECT_LT((centre - Vec3d(2.5, 3.5, 4.5)).norm(), 1e-6);
  EXPECT_NEAR(diag, std::sqrt(3.0), 1e-6);
  TriangleMesh flat;
  flat.vertices = {Vec3f(1, 1, 1), Vec3f(1, 1, 1), Vec3f(1, 1, 1)};
  flat.faces = {Vec3i(0, 1, 2)};
  EXPECT_THROW(NormalizeToNocs(&flat, "point", nullptr, nullptr), InputError);
  TriangleMesh empty;
  EXPECT_THROW(NormalizeToNocs(&empty, "empty", nullptr, nullptr), InputError);
}

}  // namespace
}  // namespace rbpsim::shapes
