#include <gtest/gtest.h>

#include "core/error.h"
#include "shapes/mesh_import.h"
#include "shapes/mesh_topology.h"

namespace rbpsim::shapes {
namespace {

fs::path Data(const std::string& name) {
  return fs::path(RBPSIM_SOURCE_DIR) / "tests/shapes/data" / name;
}

void ExpectNocs(const TriangleMesh& mesh) {
  Vec3d lo, hi;
  BoundsD(mesh.vertices, &lo, &hi);
  EXPECT_LT((0.5 * (lo + hi)).norm(), 1e-6);
  EXPECT_NEAR((hi - lo).norm(), 1.0, 1e-6);
}

TEST(ImportMesh, ObjWithTwoObjectsIsMergedAndNormalized) {
  ImportOptions options;
  options.metres_per_unit = 0.01;  // centimetres
  const ImportedMesh m = ImportMesh(Data("box_two_objects.obj"), options);
  EXPECT_EQ(m.mesh.NumFaces(), 12u);
  ExpectNocs(m.mesh);
  const double diag = std::sqrt(4.0 + 16.0 + 36.0);
  EXPECT_NEAR(m.source_diag, diag, 1e-6);
  EXPECT_LT((m.source_centre - Vec3d(1, 3, 0)).norm(), 1e-6);
  EXPECT_LT((m.size - Vec3d(0.02, 0.04, 0.06)).norm(), 1e-8);
  // Closed box of volume 48 in file units, outward.
  EXPECT_NEAR(m.mesh.SignedVolume(), 48.0 / (diag * diag * diag), 1e-6);
}

TEST(ImportMesh, PlyTetrahedron) {
  const ImportedMesh m = ImportMesh(Data("tetra.ply"));
  EXPECT_EQ(m.mesh.NumFaces(), 4u);
  EXPECT_EQ(m.mesh.NumVertices(), 4u);
  ExpectNocs(m.mesh);
  EXPECT_NEAR(m.source_diag, std::sqrt(12.0), 1e-6);
  const TopologyReport t = AnalyzeTopology(m.mesh);
  EXPECT_TRUE(t.ClosedOutward());
  EXPECT_NEAR(m.mesh.SignedVolume(), (8.0 / 6.0) / std::pow(12.0, 1.5), 1e-7);
}

TEST(ImportMesh, GltfNodeTransformsAreApplied) {
  // Two nodes share one unit tetrahedron; the second is translated by (3,0,0)
  // and scaled by 2, so the merged bounds are [0,5] x [0,2] x [0,2].
  const ImportedMesh m = ImportMesh(Data("two_tetra_nodes.gltf"));
  EXPECT_EQ(m.mesh.NumFaces(), 8u);
  EXPECT_LT((m.size - Vec3d(5, 2, 2)).norm(), 1e-6);
  ExpectNocs(m.mesh);
  const double d = std::sqrt(33.0);
  EXPECT_NEAR(m.mesh.SignedVolume(), (1.0 / 6.0 + 8.0 / 6.0) / (d * d * d), 1e-7);
}

TEST(ImportMesh, BadInputIsInputError) {
  EXPECT_THROW(ImportMesh(Data("does_not_exist.obj")), InputError);
  EXPECT_THROW(ImportMesh(Data("no_faces.obj")), InputError);
  EXPECT_THROW(ImportMesh(Data("nan_vertex.obj")), InputError);
  EXPECT_THROW(ImportMesh(Data("")), InputError);  // a folder
  ImportOptions bad;
  bad.metres_per_unit = 0;
  EXPECT_THROW(ImportMesh(Data("tetra.ply"), bad), InputError);
}

TEST(ImportMesh, InstanceFromImportKeepsMetricSize) {
  const ImportedMesh m = ImportMesh(Data("tetra.ply"));
  const ShapeInstance inst = InstanceFromImport(m, Category::kCan);
  EXPECT_EQ(inst.face_part.size(), inst.mesh.NumFaces());
  EXPECT_NEAR(inst.scale, std::sqrt(12.0), 1e-6);
}

}  // namespace
}  // namespace rbpsim::shapes
