#include "shapes/mesh_builder.h"

#include <cmath>

#include "core/error.h"

namespace rbpsim::shapes::internal {

void BuiltMesh::AppendShell(std::vector<Vec3d> v, std::vector<Vec3i> f, uint8_t part) {
  double volume = 0.0;
  for (const Vec3i& t : f) volume += v[t[0]].dot(v[t[1]].cross(v[t[2]])) / 6.0;
  RBPSIM_CHECK(volume != 0.0);
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), v.begin(), v.end());
  for (const Vec3i& t : f) {
    faces.push_back(volume > 0 ? Vec3i(t[0] + offset, t[1] + offset, t[2] + offset)
                               : Vec3i(t[0] + offset, t[2] + offset, t[1] + offset));
    face_part.push_back(part);
  }
}

void Profile::LineTo(const Vec2d& p, int n) {
  RBPSIM_CHECK(!points_.empty());
  const Vec2d a = points_.back();
  for (int i = 1; i <= n; ++i) points_.push_back(a + (p - a) * (static_cast<double>(i) / n));
}

void Profile::CurveTo(const std::function<Vec2d(double)>& c, int n) {
  for (int i = 1; i <= n; ++i) points_.push_back(c(static_cast<double>(i) / n));
}

void AddRevolution(const Profile& profile, int segments, uint8_t part, BuiltMesh* out,
                   const std::function<Vec3d(const Vec3d&)>& place) {
  const auto& p = profile.points();
  RBPSIM_CHECK_GE(p.size(), 3u);
  RBPSIM_CHECK_EQ(p.front().x(), 0.0);
  RBPSIM_CHECK_EQ(p.back().x(), 0.0);
  RBPSIM_CHECK_GE(segments, 3);
  const int rings = static_cast<int>(p.size()) - 2;
  std::vector<Vec3d> v;
  std::vector<Vec3i> f;
  v.emplace_back(0.0, p.front().y(), 0.0);  // vertex 0: first pole
  for (int i = 0; i < rings; ++i) {
    const Vec2d& q = p[i + 1];
    RBPSIM_CHECK_GT(q.x(), 0.0);
    for (int j = 0; j < segments; ++j) {
      const double phi = 2.0 * M_PI * j / segments;
      v.emplace_back(q.x() * std::cos(phi), q.y(), q.x() * std::sin(phi));
    }
  }
  const int last_pole = static_cast<int>(v.size());
  v.emplace_back(0.0, p.back().y(), 0.0);
  auto ring = [segments](int i, int j) { return 1 + i * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) f.emplace_back(0, ring(0, j), ring(0, j + 1));
  for (int i = 0; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      f.emplace_back(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      f.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  }
  for (int j = 0; j < segments; ++j)
    f.emplace_back(last_pole, ring(rings - 1, j + 1), ring(rings - 1, j));
  if (place) {
    for (Vec3d& x : v) x = place(x);
  }
  out->AppendShell(std::move(v), std::move(f), part);
}

void AddBox(const Vec3d& lo, const Vec3d& hi, const Vec3i& n, uint8_t part, BuiltMesh* out,
            const std::function<Vec3d(const Vec3d&)>& place) {
  RBPSIM_CHECK((n.array() >= 1).all());
  // Dense lattice index (-1 = not created yet); surface vertices are shared.
  std::vector<int> index(static_cast<size_t>(n[0] + 1) * (n[1] + 1) * (n[2] + 1), -1);
  std::vector<Vec3d> v;
  std::vector<Vec3i> f;
  auto vertex = [&](const Vec3i& g) {
    int& slot = index[(static_cast<size_t>(g[0]) * (n[1] + 1) + g[1]) * (n[2] + 1) + g[2]];
    if (slot >= 0) return slot;
    Vec3d x;
    for (int a = 0; a < 3; ++a) x[a] = lo[a] + (hi[a] - lo[a]) * g[a] / n[a];
    v.push_back(place ? place(x) : x);
    slot = static_cast<int>(v.size()) - 1;
    return slot;
  };
  for (int a = 0; a < 3; ++a) {
    // (b, c) cyclic after a, so e_b x e_c = e_a: counter-clockwise seen from +a.
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      for (int i = 0; i < n[b]; ++i) {
        for (int j = 0; j < n[c]; ++j) {
          auto g = [&](int di, int dj) {
            Vec3i q;
            q[a] = side == 0 ? 0 : n[a];
            q[b] = i + di;
            q[c] = j + dj;
            return vertex(q);
          };
          const int v00 = g(0, 0), v10 = g(1, 0), v11 = g(1, 1), v01 = g(0, 1);
          if (side == 1) {
            f.emplace_back(v00, v10, v11);
            f.emplace_back(v00, v11, v01);
          } else {
            f.emplace_back(v00, v11, v10);
            f.emplace_back(v00, v01, v11);
          }
        }
      }
    }
  }
  out->AppendShell(std::move(v), std::move(f), part);
}

void AddPlanarTube(const std::vector<Vec3d>& path, double r_plane, double r_z, int segments,
                   uint8_t part, BuiltMesh* out) {
  const int m = static_cast<int>(path.size());
  RBPSIM_CHECK_GE(m, 2);
  RBPSIM_CHECK_GE(segments, 3);
  const Vec3d binormal(0, 0, 1);
  std::vector<Vec3d> v;
  std::vector<Vec3i> f;
  for (int i = 0; i < m; ++i) {
    const Vec3d tangent = (path[std::min(i + 1, m - 1)] - path[std::max(i - 1, 0)]).normalized();
    const Vec3d normal = binormal.cross(tangent).normalized();
    for (int j = 0; j < segments; ++j) {
      const double psi = 2.0 * M_PI * j / segments;
      v.push_back(path[i] + r_plane * std::cos(psi) * normal + r_z * std::sin(psi) * binormal);
    }
  }
  const int cap0 = static_cast<int>(v.size());
  v.push_back(path.front());
  const int cap1 = static_cast<int>(v.size());
  v.push_back(path.back());
  auto ring = [segments](int i, int j) { return i * segments + (j % segments); };
  for (int i = 0; i + 1 < m; ++i) {
    for (int j = 0; j < segments; ++j) {
      f.emplace_back(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      f.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  }
  for (int j = 0; j < segments; ++j) {
    f.emplace_back(cap0, ring(0, j), ring(0, j + 1));
    f.emplace_back(cap1, ring(m - 1, j + 1), ring(m - 1, j));
  }
  out->AppendShell(std::move(v), std::move(f), part);
}

int Scaled(double base, double res, int min_count) {
  return std::max(min_count, static_cast<int>(std::lround(base * res)));
}

}  // namespace rbpsim::shapes::internal
