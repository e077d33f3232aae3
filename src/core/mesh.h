#pragma once
// Indexed triangle mesh, the hand-off between shapes (which makes meshes) and
// the renderer (which casts rays at them). Counter-clockwise faces seen from
// outside, so normals point outward.

#include <string>
#include <vector>

#include "core/types.h"

namespace rbpsim {

struct TriangleMesh {
  std::vector<Vec3f> vertices;  ///< metres or NOCS units, object frame
  std::vector<Vec3i> faces;     ///< vertex indices, counter-clockwise from outside

  size_t NumVertices() const { return vertices.size(); }
  size_t NumFaces() const { return faces.size(); }
  bool empty() const { return faces.empty(); }

  /// Axis-aligned bounds; both zero for an empty mesh.
  void Bounds(Vec3f* lo, Vec3f* hi) const;
  /// Signed volume (positive for a closed outward-oriented mesh), by the divergence theorem.
  double SignedVolume() const;
  /// Appends another mesh, offsetting its indices.
  void Append(const TriangleMesh& other);
  /// Throws InputError (prefixed with `what`, e.g. the file name) when the mesh
  /// is empty, has non-finite vertices or out-of-range indices.
  void Validate(const std::string& what) const;
};

}  // namespace rbpsim
