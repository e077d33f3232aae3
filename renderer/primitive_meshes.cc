#include "renderer/primitive_meshes.h"

#include <cmath>

#include "core/error.h"

namespace rbpsim::renderer {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3f V(double x, double y, double z) {
  return Vec3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
}

// Latitude-longitude grid whose radius is a function of (azimuth, polar);
// poles are single vertices so there are no slivers of zero area.
template <typename RadiusFn>
TriangleMesh MakeLatLong(int n_azimuth, int n_polar, RadiusFn radius) {
  RBPSIM_CHECK(n_azimuth >= 3 && n_polar >= 2);
  TriangleMesh mesh;
  auto point = [&](double azimuth, double polar) {
    const double r = radius(azimuth, polar);
    return V(r * std::sin(polar) * std::cos(azimuth), r * std::cos(polar),
             r * std::sin(polar) * std::sin(azimuth));
  };
  mesh.vertices.push_back(point(0.0, 0.0));  // north pole (+y)
  for (int j = 1; j < n_polar; ++j) {
    for (int i = 0; i < n_azimuth; ++i) {
      mesh.vertices.push_back(point(2.0 * kPi * i / n_azimuth, kPi * j / n_polar));
    }
  }
  mesh.vertices.push_back(point(0.0, kPi));  // south pole
  const int south = static_cast<int>(mesh.vertices.size()) - 1;
  auto ring = [n_azimuth](int j, int i) { return 1 + (j - 1) * n_azimuth + (i % n_azimuth); };
  for (int i = 0; i < n_azimuth; ++i) mesh.faces.emplace_back(0, ring(1, i + 1), ring(1, i));
  for (int j = 1; j + 1 < n_polar; ++j) {
    for (int i = 0; i < n_azimuth; ++i) {
      const int a = ring(j, i), b = ring(j, i + 1), c = ring(j + 1, i), d = ring(j + 1, i + 1);
      mesh.faces.emplace_back(a, b, d);
      mesh.faces.emplace_back(a, d, c);
    }
  }
  for (int i = 0; i < n_azimuth; ++i) {
    mesh.faces.emplace_back(south, ring(n_polar - 1, i), ring(n_polar - 1, i + 1));
  }
  return mesh;
}

}  // namespace

TriangleMesh MakeUnitQuadXZ() {
  TriangleMesh mesh;
  mesh.vertices = {V(-0.5, 0, -0.5), V(0.5, 0, -0.5), V(0.5, 0, 0.5), V(-0.5, 0, 0.5)};
  mesh.faces = {Vec3i(0, 1, 2), Vec3i(0, 2, 3)};
  return mesh;
}

TriangleMesh MakeUnitBox() {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.push_back(V((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5));
  }
  // Two triangles per face, counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    mesh.faces.emplace_back(q[0], q[1], q[2]);
    mesh.faces.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

TriangleMesh MakeUnitCylinder(int segments, int rings) {
  RBPSIM_CHECK(segments >= 3 && rings >= 1);
  TriangleMesh mesh;
  for (int j = 0; j <= rings; ++j) {
    const double y = -0.5 + static_cast<double>(j) / rings;
    for (int i = 0; i < segments; ++i) {
      const double a = 2.0 * kPi * i / segments;
      mesh.vertices.push_back(V(0.5 * std::cos(a), y, 0.5 * std::sin(a)));
    }
  }
  auto at = [segments](int j, int i) { return j * segments + (i % segments); };
  for (int j = 0; j < rings; ++j) {
    for (int i = 0; i < segments; ++i) {
      mesh.faces.emplace_back(at(j, i), at(j + 1, i + 1), at(j, i + 1));
      mesh.faces.emplace_back(at(j, i), at(j + 1, i), at(j + 1, i + 1));
    }
  }
  const int bottom = static_cast<int>(mesh.vertices.size());
  mesh.vertices.push_back(V(0, -0.5, 0));
  const int top = bottom + 1;
  mesh.vertices.push_back(V(0, 0.5, 0));
  for (int i = 0; i < segments; ++i) {
    mesh.faces.emplace_back(bottom, at(0, i), at(0, i + 1));
    mesh.faces.emplace_back(top, at(rings, i + 1), at(rings, i));
  }
  return mesh;
}

TriangleMesh MakeUvSphere(double radius, int n_azimuth, int n_polar) {
  return MakeLatLong(n_azimuth, n_polar, [radius](double, double) { return radius; });
}

TriangleMesh MakeBumpySphere(double radius, double amplitude, int k, int n_azimuth, int n_polar) {
  return MakeLatLong(n_azimuth, n_polar, [=](double azimuth, double polar) {
    return radius * (1.0 + amplitude * std::sin(k * azimuth) * std::sin(k * polar));
  });
}

TriangleMesh MakeDisc(double radius, int segments) {
  RBPSIM_CHECK(segments >= 3);
  TriangleMesh mesh;
  mesh.vertices.push_back(V(0, 0, 0));
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * kPi * i / segments;
    mesh.vertices.push_back(V(radius * std::cos(a), radius * std::sin(a), 0));
  }
  for (int i = 0; i < segments; ++i) {
    mesh.faces.emplace_back(0, 1 + (i + 1) % segments, 1 + i);
  }
  return mesh;
}

double NormalizeToNocsFrame(TriangleMesh* mesh) {
  if (mesh->vertices.empty()) ThrowInputError("NormalizeToNocsFrame: mesh has no vertices");
  Vec3f lo, hi;
  mesh->Bounds(&lo, &hi);
  const Vec3f centre = 0.5f * (lo + hi);
  const double diagonal = (hi - lo).cast<double>().norm();
  if (!(diagonal > 0.0) || !std::isfinite(diagonal)) {
    ThrowInputError("NormalizeToNocsFrame: mesh bbox diagonal is {} (need > 0)", diagonal);
  }
  for (Vec3f& v : mesh->vertices) {
    v = ((v - centre).cast<double>() / diagonal).cast<float>();
  }
  return diagonal;
}

}  // namespace rbpsim::renderer
