#include "shapes/generate.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "shapes/mesh_topology.h"
#include "shapes/param_space.h"

namespace rbpsim::shapes {
namespace {

class GenerateAll : public ::testing::TestWithParam<std::tuple<Category, Family>> {};

TEST_P(GenerateAll, ClosedOutwardNormalizedAndInFamily) {
  const auto [category, family] = GetParam();
  for (uint64_t seed = 0; seed < 4; ++seed) {
    Rng rng = Rng::Derive(seed, {static_cast<uint64_t>(category)});
    const ShapeInstance inst = Generate(category, family, rng);
    SCOPED_TRACE(::testing::Message()
                 << CategoryName(category) << " " << FamilyName(family) << " seed " << seed);
    const TopologyReport topo = AnalyzeTopology(inst.mesh);
    EXPECT_EQ(topo.open_or_nonmanifold_edges, 0);
    EXPECT_EQ(topo.inconsistent_edges, 0);
    EXPECT_EQ(topo.degenerate_faces, 0);
    EXPECT_EQ(topo.nonmanifold_vertices, 0);
    for (double v : topo.shell_volumes) EXPECT_GT(v, 0.0);
    EXPECT_TRUE(topo.ClosedOutward());
    EXPECT_GT(inst.mesh.SignedVolume(), 0.0);

    // NOCS frame: centre 0, diagonal 1.
    Vec3d lo, hi;
    BoundsD(inst.mesh.vertices, &lo, &hi);
    EXPECT_LT((0.5 * (lo + hi)).norm(), 1e-6);
    EXPECT_NEAR((hi - lo).norm(), 1.0, 1e-6);
    EXPECT_NEAR(inst.size.norm(), inst.scale, 1e-6 * inst.scale);
    EXPECT_TRUE(((hi - lo) * inst.scale - inst.size).cwiseAbs().maxCoeff() < 1e-9);
    EXPECT_NEAR(inst.scale / MeanSizeReal(category).norm(), 1.0, 0.15 + 1e-9);

    // No two parts share a face's plane where both are visible: a ray
    // caster could report either, depending on its traversal (issue 19).
    EXPECT_EQ(CountCoincidentFacePairs(inst.mesh), 0);

    EXPECT_TRUE(InFamily(category, family, inst.params));
    EXPECT_EQ(inst.face_part.size(), inst.mesh.NumFaces());
    EXPECT_GT(inst.mesh.NumFaces(), 7500u);
    EXPECT_LT(inst.mesh.NumFaces(), 12500u);
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, GenerateAll,
                         ::testing::Combine(::testing::ValuesIn(kAllCategories.begin(),
                                                                kAllCategories.end()),
                                            ::testing::Values(Family::kTrain, Family::kHeldOut)));

TEST(ParamSpace, FamiliesAreDisjointInEveryCategory) {
  for (Category c : kAllCategories) {
    bool any_disjoint = false;
    for (const ParamSpec& p : ParamSpecs(c)) any_disjoint = any_disjoint || p.Disjoint();
    EXPECT_TRUE(any_disjoint) << CategoryName(c);
    Rng rng(7);
    for (int i = 0; i < 100; ++i) {
      EXPECT_FALSE(InFamily(c, Family::kTrain, SampleParams(c, Family::kHeldOut, rng)));
      EXPECT_FALSE(InFamily(c, Family::kHeldOut, SampleParams(c, Family::kTrain, rng)));
    }
  }
}

TEST(Generate, SameSeedSameBytesOtherSeedOtherShape) {
  for (Category c : kAllCategories) {
    Rng a(42), b(42), other(43);
    const ShapeInstance x = Generate(c, Family::kTrain, a);
    const ShapeInstance y = Generate(c, Family::kTrain, b);
    const ShapeInstance z = Generate(c, Family::kTrain, other);
    ASSERT_EQ(x.mesh.vertices.size(), y.mesh.vertices.size());
    EXPECT_EQ(0, std::memcmp(x.mesh.vertices.data(), y.mesh.vertices.data(),
                             x.mesh.vertices.size() * sizeof(Vec3f)));
    EXPECT_EQ(x.mesh.faces, y.mesh.faces);
    EXPECT_EQ(x.params, y.params);
    EXPECT_EQ(x.scale, y.scale);
    EXPECT_NE(x.params, z.params);
    // Same topology for any parameters (the priors' correspondence).
    EXPECT_EQ(x.mesh.faces, z.mesh.faces) << CategoryName(c);
  }
}

TEST(Generate, TriangleCountFollowsTarget) {
  for (int target : {2000, 5000, 20000}) {
    GeneratorOptions options;
    options.target_triangles = target;
    for (Category c : kAllCategories) {
      Rng rng(1);
      const size_t n = Generate(c, Family::kTrain, rng, options).mesh.NumFaces();
      EXPECT_GT(n, 0.75 * target) << CategoryName(c);
      EXPECT_LT(n, 1.25 * target) << CategoryName(c);
    }
  }
}

// Frame conventions of architecture.md.
TEST(Generate, PartsPointWhereTheFrameSays) {
  Rng rng(3);
  auto part_centroid = [](const ShapeInstance& inst, uint8_t part) {
    Vec3d sum = Vec3d::Zero();
    int n = 0;
    for (size_t i = 0; i < inst.mesh.NumFaces(); ++i) {
      if (inst.face_part[i] != part) continue;
      for (int k = 0; k < 3; ++k) sum += inst.mesh.vertices[inst.mesh.faces[i][k]].cast<double>();
      n += 3;
    }
    return Vec3d(sum / std::max(n, 1));
  };
  const ShapeInstance mug = Generate(Category::kMug, Family::kTrain, rng);
  const Vec3d handle = part_centroid(mug, kPartHandle);
  EXPECT_GT(handle.x(), 0.25);
  EXPECT_NEAR(handle.z(), 0.0, 1e-3);
  const ShapeInstance camera = Generate(Category::kCamera, Family::kTrain, rng);
  EXPECT_GT(part_centroid(camera, kPartLens).x(), part_centroid(camera, kPartBody).x() + 0.1);
  const ShapeInstance laptop = Generate(Category::kLaptop, Family::kTrain, rng);
  ASSERT_TRUE(laptop.articulation.valid);
  // Base in the xz plane: thin along y, below the hinge; lid above it.
  Vec3d lo = Vec3d::Constant(1e9), hi = -lo;
  for (size_t i = 0; i < laptop.mesh.NumFaces(); ++i) {
    if (laptop.face_part[i] != kPartBody) continue;
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(laptop.mesh.vertices[laptop.mesh.faces[i][k]].cast<double>());
      hi = hi.cwiseMax(laptop.mesh.vertices[laptop.mesh.faces[i][k]].cast<double>());
    }
  }
  EXPECT_LT(hi.y() - lo.y(), 0.1 * (hi.x() - lo.x()));
  EXPECT_LT(hi.y(), laptop.articulation.hinge.y());
  EXPECT_GT(lo.x(), laptop.articulation.hinge.x());
  EXPECT_GT(part_centroid(laptop, kPartLid).y(), laptop.articulation.hinge.y() + 0.1);
  // Symmetric categories: symmetric about y (x and z extents equal).
  for (Category c : {Category::kBottle, Category::kBowl, Category::kCan}) {
    const ShapeInstance s = Generate(c, Family::kTrain, rng);
    EXPECT_NEAR(s.size.x(), s.size.z(), 1e-3 * s.scale) << CategoryName(c);
  }
}

TEST(Generate, BadOptionsAndParamsAreInputErrors) {
  GeneratorOptions options;
  options.target_triangles = 10;
  Rng rng(0);
  EXPECT_THROW(Generate(Category::kMug, Family::kTrain, rng, options), InputError);
  EXPECT_THROW(GenerateFromParams(Category::kMug, Family::kTrain, {1.0}, 0.1), InputError);
  std::vector<double> p = SampleParams(Category::kCan, Family::kTrain, rng);
  p[0] = std::nan("");
  EXPECT_THROW(GenerateFromParams(Category::kCan, Family::kTrain, p, 0.1), InputError);
  EXPECT_THROW(ParseFamily("validation"), InputError);
}

}  // namespace
}  // namespace rbpsim::shapes
