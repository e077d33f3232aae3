#include "shapes/mesh_topology.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <unordered_map>

#include "core/error.h"

namespace rbpsim::shapes {
namespace {

uint64_t EdgeKey(int a, int b) {
  return (static_cast<uint64_t>(std::min(a, b)) << 32) | static_cast<uint32_t>(std::max(a, b));
}

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Whether two triangles of one plane, projected to 2D, overlap with
// positive area: no edge of either separates them (separating axis test;
// touching along an edge or at a point, within `eps`, does not count).
bool TrianglesOverlap2D(const std::array<Eigen::Vector2d, 3>& p,
                        const std::array<Eigen::Vector2d, 3>& q, double eps) {
  auto separated_by_edges_of = [eps](const std::array<Eigen::Vector2d, 3>& a,
                                     const std::array<Eigen::Vector2d, 3>& b) {
    const double orient =
        (a[1] - a[0]).x() * (a[2] - a[0]).y() - (a[1] - a[0]).y() * (a[2] - a[0]).x();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d e = a[(k + 1) % 3] - a[k];
      const Eigen::Vector2d inward =
          orient > 0 ? Eigen::Vector2d(-e.y(), e.x()) : Eigen::Vector2d(e.y(), -e.x());
      const double len = inward.norm();
      if (len == 0) return true;  // degenerate: no area to overlap
      bool all_outside = true;
      for (const Eigen::Vector2d& v : b) all_outside &= inward.dot(v - a[k]) / len <= eps;
      if (all_outside) return true;
    }
    return false;
  };
  return !separated_by_edges_of(p, q) && !separated_by_edges_of(q, p);
}

}  // namespace

bool TopologyReport::ClosedOutward() const {
  if (!ClosedManifold() || shell_volumes.empty()) return false;
  return std::all_of(shell_volumes.begin(), shell_volumes.end(), [](double v) { return v > 0; });
}

std::vector<int> FaceShells(const TriangleMesh& mesh, int* num_shells) {
  const int n = static_cast<int>(mesh.vertices.size());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Vec3i& f : mesh.faces) {
    for (int k = 1; k < 3; ++k) {
      const int a = Find(parent, f[0]), b = Find(parent, f[k]);
      if (a != b) parent[a] = b;
    }
  }
  std::unordered_map<int, int> shell_of_root;
  std::vector<int> shells;
  shells.reserve(mesh.faces.size());
  for (const Vec3i& f : mesh.faces) {
    const int root = Find(parent, f[0]);
    auto it = shell_of_root.emplace(root, static_cast<int>(shell_of_root.size())).first;
    shells.push_back(it->second);
  }
  *num_shells = static_cast<int>(shell_of_root.size());
  return shells;
}

TopologyReport AnalyzeTopology(const TriangleMesh& mesh) {
  TopologyReport report;
  // Per undirected edge: number of uses and the sum of +1 (a<b) / -1 (a>b) directions.
  struct EdgeUse {
    int count = 0;
    int direction = 0;
  };
  std::unordered_map<uint64_t, EdgeUse> edges;
  edges.reserve(mesh.faces.size() * 2);
  // Per vertex: link edges b->c of its incident faces (for the fan check).
  std::vector<std::vector<std::pair<int, int>>> link(mesh.vertices.size());
  for (const Vec3i& f : mesh.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
      ++report.degenerate_faces;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3], c = f[(k + 2) % 3];
      EdgeUse& e = edges[EdgeKey(a, b)];
      ++e.count;
      e.direction += a < b ? 1 : -1;
      link[a].emplace_back(b, c);
    }
  }
  report.num_edges = static_cast<int>(edges.size());
  for (const auto& [key, e] : edges) {
    if (e.count != 2) {
      ++report.open_or_nonmanifold_edges;
    } else if (e.direction != 0) {
      ++report.inconsistent_edges;
    }
  }
  // A manifold vertex's link edges form one cycle b0->b1->...->b0.
  for (auto& l : link) {
    if (l.empty()) continue;
    std::unordered_map<int, int> next;
    bool ok = true;
    for (const auto& [b, c] : l) ok = ok && next.emplace(b, c).second;
    if (ok) {
      int steps = 0;
      int x = l.front().first;
      do {
        auto it = next.find(x);
        if (it == next.end()) {
          ok = false;
          break;
        }
        x = it->second;
        ++steps;
      } while (x != l.front().first && steps <= static_cast<int>(l.size()));
      ok = ok && steps == static_cast<int>(l.size());
    }
    if (!ok) ++report.nonmanifold_vertices;
  }
  int num_shells = 0;
  const std::vector<int> shells = FaceShells(mesh, &num_shells);
  report.shell_volumes.assign(num_shells, 0.0);
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const Vec3i& f = mesh.faces[i];
    const Vec3d a = mesh.vertices[f[0]].cast<double>();
    const Vec3d b = mesh.vertices[f[1]].cast<double>();
    const Vec3d c = mesh.vertices[f[2]].cast<double>();
    report.shell_volumes[shells[i]] += a.dot(b.cross(c)) / 6.0;
  }
  return report;
}

int CountCoincidentFacePairs(const TriangleMesh& mesh, double tolerance) {
  int num_shells = 0;
  const std::vector<int> shells = FaceShells(mesh, &num_shells);
  // Group faces by plane: the unit normal with its sign fixed (largest
  // component positive, so both orientations meet) rounded to a grid coarser
  // than `tolerance`, then sweep each group in order of plane offset.
  struct PlaneFace {
    double offset;
    int face;
    int axis;  // the normal's dominant axis: the projection drops it
  };
  std::map<std::array<int64_t, 3>, std::vector<PlaneFace>> groups;
  const double grid = 100 * tolerance;
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const Vec3i& f = mesh.faces[i];
    const Vec3d a = mesh.vertices[f[0]].cast<double>();
    const Vec3d n =
        (mesh.vertices[f[1]].cast<double>() - a).cross(mesh.vertices[f[2]].cast<double>() - a);
    if (n.norm() == 0) continue;
    int axis = 0;
    n.cwiseAbs().maxCoeff(&axis);
    const Vec3d u = (n[axis] > 0 ? 1.0 : -1.0) * n.normalized();
    const std::array<int64_t, 3> key = {std::llround(u.x() / grid), std::llround(u.y() / grid),
                                        std::llround(u.z() / grid)};
    groups[key].push_back({u.dot(a), static_cast<int>(i), axis});
  }
  auto projected = [&mesh](int face, int axis) {
    std::array<Eigen::Vector2d, 3> p;
    for (int k = 0; k < 3; ++k) {
      const Vec3f& v = mesh.vertices[mesh.faces[face][k]];
      p[k] = Eigen::Vector2d(v[(axis + 1) % 3], v[(axis + 2) % 3]);
    }
    return p;
  };
  int pairs = 0;
  for (auto& [key, faces] : groups) {
    std::sort(faces.begin(), faces.end(),
              [](const PlaneFace& x, const PlaneFace& y) { return x.offset < y.offset; });
    for (size_t i = 0; i < faces.size(); ++i) {
      for (size_t j = i + 1; j < faces.size() && faces[j].offset - faces[i].offset <= tolerance;
           ++j) {
        if (shells[faces[i].face] == shells[faces[j].face]) continue;
        pairs += TrianglesOverlap2D(projected(faces[i].face, faces[i].axis),
                                    projected(faces[j].face, faces[i].axis), tolerance);
      }
    }
  }
  return pairs;
}

void BoundsD(const std::vector<Vec3f>& vertices, Vec3d* lo, Vec3d* hi) {
  *lo = Vec3d::Constant(std::numeric_limits<double>::infinity());
  *hi = -*lo;
  for (const Vec3f& v : vertices) {
    *lo = lo->cwiseMin(v.cast<double>());
    *hi = hi->cwiseMax(v.cast<double>());
  }
}

void NormalizeToNocs(TriangleMesh* mesh, const std::string& what, Vec3d* centre, double* diag) {
  mesh->Validate(what);
  Vec3d lo, hi;
  BoundsD(mesh->vertices, &lo, &hi);
  const Vec3d c = 0.5 * (lo + hi);
  const double d = (hi - lo).norm();
  if (!(d > 0) || !std::isfinite(d)) ThrowInputError("{}: mesh has zero extent", what);
  for (Vec3f& v : mesh->vertices) v = ((v.cast<double>() - c) / d).cast<float>();
  if (centre) *centre = c;
  if (diag) *diag = d;
}

}  // namespace rbpsim::shapes
