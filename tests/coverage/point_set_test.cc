#include "coverage/point_set.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"

namespace rbpsim::coverage {
namespace {

// A UV sphere of radius r at the origin (outward faces).
TriangleMesh Sphere(double r, int rings = 48, int segments = 96) {
  TriangleMesh m;
  for (int i = 0; i <= rings; ++i) {
    const double theta = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * M_PI * j / segments;
      m.vertices.push_back(Vec3f(r * std::sin(theta) * std::cos(phi), r * std::cos(theta),
                                 r * std::sin(theta) * std::sin(phi)));
    }
  }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = i * segments + j, b = i * segments + (j + 1) % segments;
      const int c = a + segments, d = b + segments;
      m.faces.push_back(Vec3i(a, b, c));
      m.faces.push_back(Vec3i(b, d, c));
    }
  return m;
}

TEST(SampleSurface, PointsLieOnTheSurfaceAndAreDeterministic) {
  Rng a = Rng::Derive(1, {2}), b = Rng::Derive(1, {2});
  const Points3f p = SampleSurface(Sphere(1.0), 2000, a);
  const Points3f q = SampleSurface(Sphere(1.0), 2000, b);
  EXPECT_EQ(p, q);
  // Triangles are chords: radius within [cos(half the cell diagonal), 1].
  for (int i = 0; i < p.rows(); ++i) {
    EXPECT_LE(p.row(i).norm(), 1.0 + 1e-5);
    EXPECT_GE(p.row(i).norm(), 0.998);
  }
  // Uniform by area: the mean of y over a sphere is 0, of |y| is 1/2.
  double abs_y = 0;
  for (int i = 0; i < p.rows(); ++i) abs_y += std::fabs(p(i, 1)) / p.rows();
  EXPECT_NEAR(abs_y, 0.5, 0.02);
}

TEST(Chamfer, ShapeWithItselfIsZero) {
  Rng rng = Rng::Derive(3, {1});
  const PointSet a(SampleSurface(Sphere(0.5), 4096, rng));
  EXPECT_EQ(Chamfer(a, a, 1024), 0.0);
}

TEST(Chamfer, ConcentricSpheresMatchTheClosedForm) {
  // Every point of the sphere of radius r is |1 - r| from the unit sphere, so
  // CD = |1 - r| plus the sampling floor (nearest sample farther than the surface).
  for (const double r : {0.5, 0.8, 0.95, 1.2}) {
    Rng ra = Rng::Derive(5, {1}), rb = Rng::Derive(5, {2});
    const PointSet a(SampleSurface(Sphere(1.0), 16384, ra));
    const PointSet b(SampleSurface(Sphere(r), 16384, rb));
    const double cd = Chamfer(a, b, 2048);
    // Floor at 16384 points on 4 pi: mean NN distance ~ 0.5 / sqrt(16384 / 4 pi) = 0.014 when
    // the offset is 0, and far smaller once |1 - r| dominates (sqrt(d^2 + s^2) - d ~ s^2 / 2d).
    // The mesh is a polyhedron inside the sphere: chords sag by up to 1 - cos(pi / 96) = 5.4e-4.
    EXPECT_GE(cd, std::fabs(1 - r) - 1e-3) << r;
    EXPECT_NEAR(cd, std::fabs(1 - r), 0.004) << r;
  }
}

TEST(Chamfer, TwoSamplingsOfOneShapeGiveTheFloor) {
  Rng ra = Rng::Derive(7, {1}), rb = Rng::Derive(7, {2});
  const PointSet a(SampleSurface(Sphere(1.0), 16384, ra));
  const PointSet b(SampleSurface(Sphere(1.0), 16384, rb));
  // Poisson points of density rho on a plane: mean NN distance 0.5 / sqrt(rho).
  const double expected = 0.5 / std::sqrt(16384 / (4 * M_PI));
  EXPECT_NEAR(Chamfer(a, b, 2048), expected, 0.15 * expected);
}

TEST(PointSet, SurvivesAMove) {
  Rng rng = Rng::Derive(9, {1});
  PointSet a(SampleSurface(Sphere(1.0), 512, rng));
  const Vec3f q(0.f, 2.f, 0.f);
  const float before = a.NearestDistance(q);
  PointSet b(std::move(a));
  EXPECT_EQ(b.NearestDistance(q), before);
  EXPECT_NEAR(before, 1.0, 0.05);  // 512 samples: ~0.09 apart
}

}  // namespace
}  // namespace rbpsim::coverage
