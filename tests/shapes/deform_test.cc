#include "shapes/deform.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "shapes/generate.h"
#include "shapes/mesh_topology.h"

namespace rbpsim::shapes {
namespace {

DeformationRecord A1(int axis, double gmin, double gmax, Vec3d gamma) {
  DeformationRecord d;
  d.kind = DeformKind::kNonLinear;
  d.axis = axis;
  d.gamma_min = gmin;
  d.gamma_max = gmax;
  d.gamma = gamma;
  d.gamma[axis] = 1.0;
  return d;
}

TEST(A1, HandComputedPoints) {
  const Vec3d extents(0.5, 0.8, 0.3);
  const Articulation none;
  const DeformationRecord d = A1(1, 0.8, 1.2, Vec3d(1.1, 1.0, 1.1));
  // p_y = 0.2, e_y = 0.8: P* = 0.25, S = 0.8 + 4 * 0.4 * 0.0625 = 0.9.
  const Vec3d q = DeformPoint(d, extents, none, Vec3d(0.1, 0.2, -0.1), false);
  EXPECT_NEAR(q.x(), 0.11, 1e-12);
  EXPECT_NEAR(q.y(), 0.18, 1e-12);
  EXPECT_NEAR(q.z(), -0.11, 1e-12);
  // Centre of the axis: gamma_min; ends: gamma_max.
  EXPECT_NEAR(DeformPoint(d, extents, none, Vec3d(0, 1e-3, 0), false).y(),
              0.8e-3 + 4 * 0.4 * 1.25e-3 * 1.25e-3 * 1e-3, 1e-15);
  EXPECT_NEAR(DeformPoint(d, extents, none, Vec3d(0, -0.4, 0), false).y(), -0.48, 1e-12);
  // Camera: the x axis. p_x = -0.125, e_x = 0.5: P* = -0.25, S = 0.9.
  const DeformationRecord dx = A1(0, 0.8, 1.2, Vec3d(1.0, 0.9, 0.9));
  const Vec3d r = DeformPoint(dx, extents, none, Vec3d(-0.125, 0.2, 0.1), false);
  EXPECT_NEAR(r.x(), -0.1125, 1e-12);
  EXPECT_NEAR(r.y(), 0.18, 1e-12);
  EXPECT_NEAR(r.z(), 0.09, 1e-12);
}

TEST(A1, MeshIsRenormalizedAndSizeRecomputed) {
  Rng rng(5);
  const ShapeInstance bottle = Generate(Category::kBottle, Family::kTrain, rng);
  const DeformationRecord d = A1(1, 0.75, 1.25, Vec3d::Constant(0.9));
  const ShapeInstance out = Deform(bottle, d);
  Vec3d lo, hi;
  BoundsD(out.mesh.vertices, &lo, &hi);
  EXPECT_LT((0.5 * (lo + hi)).norm(), 1e-6);
  EXPECT_NEAR((hi - lo).norm(), 1.0, 1e-6);
  // Extents: x, z scale by gamma, y by gamma_max (S is monotone).
  const Vec3d expected = bottle.size.cwiseProduct(Vec3d(0.9, 1.25, 0.9));
  EXPECT_LT((out.size - expected).cwiseAbs().maxCoeff(), 1e-6 * bottle.scale);
  EXPECT_NEAR(out.scale, out.size.norm(), 1e-12);
  EXPECT_TRUE(AnalyzeTopology(out.mesh).ClosedOutward());
  EXPECT_EQ(out.deformation.kind, DeformKind::kNonLinear);
}

TEST(Linear, IsA1WithEqualGammasAndAPureAxisScaling) {
  Rng rng(9);
  const ShapeInstance mug = Generate(Category::kMug, Family::kTrain, rng);
  const Vec3d e(1.15, 0.85, 0.95);
  DeformationRecord linear;
  linear.kind = DeformKind::kLinear;
  linear.axis = 1;
  linear.gamma_min = linear.gamma_max = e.y();
  linear.gamma = Vec3d(e.x(), 1.0, e.z());
  DeformationRecord a1 = linear;
  a1.kind = DeformKind::kNonLinear;
  const ShapeInstance x = Deform(mug, linear), y = Deform(mug, a1);
  // Pure per-axis scaling, then renormalization.
  const Vec3d diag_scale = mug.size.cwiseProduct(e);
  Vec3d lo, hi;
  BoundsD(mug.mesh.vertices, &lo, &hi);
  const Vec3d c0 = 0.5 * (lo + hi);
  for (size_t i = 0; i < mug.mesh.NumVertices(); ++i) {
    const Vec3d v = mug.mesh.vertices[i].cast<double>();
    const Vec3d expected =
        (e.cwiseProduct(v) - e.cwiseProduct(c0)) / (diag_scale.norm() / mug.scale);
    ASSERT_LT((x.mesh.vertices[i].cast<double>() - expected).norm(), 2e-6) << i;
    ASSERT_EQ(x.mesh.vertices[i], y.mesh.vertices[i]) << i;
  }
  EXPECT_LT((x.size - diag_scale).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Linear, SampledSymmetricCategoriesShareXAndZ) {
  Rng rng(2);
  for (int i = 0; i < 20; ++i) {
    const DeformationRecord d = SampleDeformation(Category::kCan, DeformMode::kLinear, {}, rng);
    EXPECT_EQ(d.gamma_min, d.gamma_max);
    EXPECT_EQ(d.gamma.x(), d.gamma.z());
    EXPECT_GE(d.gamma_max, 0.8);
    EXPECT_LE(d.gamma_max, 1.2);
  }
}

TEST(A1, SampledRangesFollowTheOptions) {
  Rng rng(4);
  DeformationOptions code;
  code.a1_ranges = A1Ranges::kReleasedCode;
  for (int i = 0; i < 200; ++i) {
    const DeformationRecord p = SampleDeformation(Category::kBowl, DeformMode::kNonLinear, {}, rng);
    EXPECT_GE(p.gamma_max, 1.0);
    EXPECT_LE(p.gamma_max, 1.3);
    EXPECT_GE(p.gamma_min, 0.7);
    EXPECT_LE(p.gamma_min, 1.0);
    EXPECT_GE(p.gamma.x(), 0.8);
    EXPECT_LE(p.gamma.x(), 1.2);
    EXPECT_EQ(p.gamma.x(), p.gamma.z());
    const DeformationRecord c =
        SampleDeformation(Category::kCamera, DeformMode::kNonLinear, code, rng);
    EXPECT_EQ(c.axis, 0);
    EXPECT_GE(c.gamma_max, 1.1);
    EXPECT_LE(c.gamma_min, 0.9);
    EXPECT_EQ(c.gamma, Vec3d::Ones());
  }
}

TEST(A2, BaseStaysFixedAndLidRotatesExactly) {
  Rng rng(11);
  const ShapeInstance laptop = Generate(Category::kLaptop, Family::kTrain, rng);
  DeformationRecord d;
  d.kind = DeformKind::kLidRotation;
  d.lid_angle = -0.3;
  const ShapeInstance out = Deform(laptop, d);
  EXPECT_EQ(out.deformation.lid_angle, -0.3);
  EXPECT_NEAR(out.articulation.opening_angle, laptop.articulation.opening_angle - 0.3, 1e-12);
  const Vec3d h = laptop.articulation.hinge;
  const double c = std::cos(-0.3), s = std::sin(-0.3);
  std::vector<uint8_t> part(laptop.mesh.NumVertices());
  for (size_t i = 0; i < laptop.mesh.NumFaces(); ++i) {
    for (int k = 0; k < 3; ++k) part[laptop.mesh.faces[i][k]] = laptop.face_part[i];
  }
  int lid = 0, base = 0;
  for (size_t i = 0; i < laptop.mesh.NumVertices(); ++i) {
    // Undo the renormalization, then compare with the closed form.
    const Vec3d v =
        out.mesh.vertices[i].cast<double>() * out.deformation.diag + out.deformation.center;
    const Vec3d p = laptop.mesh.vertices[i].cast<double>();
    Vec3d expected = p;
    if (part[i] == kPartLid) {
      const Vec3d q = p - h;
      expected = h + Vec3d(c * q.x() - s * q.y(), s * q.x() + c * q.y(), q.z());
      ++lid;
    } else {
      ++base;
    }
    ASSERT_LT((v - expected).norm(), 2e-6) << i;
  }
  EXPECT_GT(lid, 100);
  EXPECT_GT(base, 100);
  // Metric base size unchanged: base extents in metres before and after.
  auto base_extent = [](const ShapeInstance& inst) {
    Vec3d lo = Vec3d::Constant(1e9), hi = -lo;
    for (size_t i = 0; i < inst.mesh.NumFaces(); ++i) {
      if (inst.face_part[i] != kPartBody) continue;
      for (int k = 0; k < 3; ++k) {
        lo = lo.cwiseMin(inst.mesh.vertices[inst.mesh.faces[i][k]].cast<double>());
        hi = hi.cwiseMax(inst.mesh.vertices[inst.mesh.faces[i][k]].cast<double>());
      }
    }
    return Vec3d((hi - lo) * inst.scale);
  };
  EXPECT_LT((base_extent(out) - base_extent(laptop)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_TRUE(AnalyzeTopology(out.mesh).ClosedOutward());
}

TEST(A2, AngleIsClampedToTheOpeningRange) {
  Rng rng(12);
  const ShapeInstance laptop = Generate(Category::kLaptop, Family::kTrain, rng);
  DeformationRecord d;
  d.kind = DeformKind::kLidRotation;
  d.lid_angle = 2.0;  // would open past 175 degrees
  const ShapeInstance out = Deform(laptop, d);
  EXPECT_NEAR(out.articulation.opening_angle, 175.0 * M_PI / 180.0, 1e-12);
  Rng r2(0);
  const ShapeInstance mug = Generate(Category::kMug, Family::kTrain, r2);
  EXPECT_THROW(Deform(mug, d), InputError);  // no hinge
}

// The point path and the mesh path agree when the points are the vertices.
TEST(PointCloud, MatchesMeshPathForEveryKind) {
  for (Category c : kAllCategories) {
    for (DeformMode mode : {DeformMode::kLinear, DeformMode::kNonLinear}) {
      Rng rng = Rng::Derive(3, {static_cast<uint64_t>(c), static_cast<uint64_t>(mode)});
      const ShapeInstance inst = Generate(c, Family::kTrain, rng);
      const DeformationRecord d = SampleDeformation(c, mode, {}, rng);
      const ShapeInstance mesh_out = Deform(inst, d);
      const Eigen::Index n = static_cast<Eigen::Index>(inst.mesh.NumVertices());
      Points3f points(n, 3), nocs(n, 3);
      for (Eigen::Index i = 0; i < n; ++i) {
        points.row(i) = inst.mesh.vertices[i].transpose() * static_cast<float>(inst.scale);
        nocs.row(i) = inst.mesh.vertices[i].transpose() + Eigen::RowVector3f::Constant(0.5f);
      }
      Vec3d size = inst.size;
      const DeformationRecord applied =
          DeformPointCloud(d, &points, &nocs, &size, &inst.articulation);
      SCOPED_TRACE(CategoryName(c));
      EXPECT_LT((size - mesh_out.size).cwiseAbs().maxCoeff(), 1e-5 * inst.scale);
      EXPECT_NEAR(applied.diag, mesh_out.deformation.diag, 1e-5);
      float worst_nocs = 0, worst_points = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        const Eigen::RowVector3f m = mesh_out.mesh.vertices[i].transpose();
        worst_nocs =
            std::max(worst_nocs, (nocs.row(i) - Eigen::RowVector3f::Constant(0.5f) - m).norm());
        worst_points =
            std::max(worst_points, (points.row(i) - m * static_cast<float>(mesh_out.scale)).norm());
      }
      EXPECT_LT(worst_nocs, 1e-5);
      EXPECT_LT(worst_points, 1e-5 * inst.scale);
    }
  }
}

TEST(PointCloud, BadInputIsInputError) {
  Points3f points(3, 3), nocs(2, 3);
  points.setZero();
  nocs.setZero();
  Vec3d size(0.1, 0.2, 0.1);
  DeformationRecord d;
  d.kind = DeformKind::kLinear;
  EXPECT_THROW(DeformPointCloud(d, &points, &nocs, &size), InputError);
  Points3f empty;
  Vec3d bad(0.1, -1, 0.1);
  EXPECT_THROW(DeformPointCloud(d, &points, &empty, &bad), InputError);
  d.kind = DeformKind::kLidRotation;
  EXPECT_THROW(DeformPointCloud(d, &points, &empty, &size), InputError);
  DeformationRecord nonmono = A1(1, 1.0, 0.5, Vec3d::Ones());
  EXPECT_THROW(DeformPointCloud(nonmono, &points, &empty, &size), InputError);
  EXPECT_THROW(ParseDeformMode("twist"), InputError);
  DeformationOptions o;
  o.gamma_lo = 2.0;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace rbpsim::shapes
