#include "core/mesh.h"

#include "core/error.h"

namespace rbpsim {

void TriangleMesh::Bounds(Vec3f* lo, Vec3f* hi) const {
  if (vertices.empty()) {
    *lo = *hi = Vec3f::Zero();
    return;
  }
  *lo = *hi = vertices.front();
  for (const Vec3f& v : vertices) {
    *lo = lo->cwiseMin(v);
    *hi = hi->cwiseMax(v);
  }
}

double TriangleMesh::SignedVolume() const {
  double volume = 0.0;
  for (const Vec3i& f : faces) {
    const Vec3d a = vertices[f[0]].cast<double>();
    const Vec3d b = vertices[f[1]].cast<double>();
    const Vec3d c = vertices[f[2]].cast<double>();
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

void TriangleMesh::Append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  faces.reserve(faces.size() + other.faces.size());
  for (const Vec3i& f : other.faces) faces.push_back(f + Vec3i::Constant(offset));
}

void TriangleMesh::Validate(const std::string& what) const {
  if (faces.empty() || vertices.empty()) ThrowInputError("{}: mesh is empty (no triangles)", what);
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite()) ThrowInputError("{}: vertex {} is not finite", what, i);
  }
  const int n = static_cast<int>(vertices.size());
  for (size_t i = 0; i < faces.size(); ++i) {
    const Vec3i& f = faces[i];
    if ((f.array() < 0).any() || (f.array() >= n).any()) {
      ThrowInputError("{}: face {} indexes a vertex outside [0, {})", what, i, n);
    }
  }
}

}  // namespace rbpsim
