#pragma once
// Topology checks and NOCS normalization for triangle meshes.

#include <vector>

#include "core/mesh.h"
#include "core/types.h"

namespace rbpsim::shapes {

struct TopologyReport {
  int num_edges = 0;
  int open_or_nonmanifold_edges = 0;  ///< undirected edges not shared by exactly 2 faces
  int inconsistent_edges = 0;         ///< edges whose two faces traverse them the same way
  int degenerate_faces = 0;           ///< faces repeating a vertex index
  int nonmanifold_vertices = 0;       ///< vertices whose face fan is not one disc
  std::vector<double> shell_volumes;  ///< signed volume per connected shell (by shared edges)

  /// Every edge in exactly two faces, consistently oriented, every vertex a
  /// single fan: a closed, oriented 2-manifold (possibly several shells).
  bool ClosedManifold() const {
    return open_or_nonmanifold_edges == 0 && inconsistent_edges == 0 && degenerate_faces == 0 &&
           nonmanifold_vertices == 0;
  }
  /// ClosedManifold() and every shell encloses positive volume (outward).
  bool ClosedOutward() const;
};

TopologyReport AnalyzeTopology(const TriangleMesh& mesh);

/// Shell id (0-based, by connected faces through shared vertices) of each face.
std::vector<int> FaceShells(const TriangleMesh& mesh, int* num_shells);

/// Pairs of faces of different shells that lie in one plane (normals
/// parallel within `tolerance`, plane offsets within `tolerance` in mesh
/// units, either orientation) and overlap with positive area. A ray caster
/// may report either face of such a pair where both are nearest, and which
/// one depends on its traversal order (packet width, ISA), so labels there
/// are not reproducible; generators must produce none.
int CountCoincidentFacePairs(const TriangleMesh& mesh, double tolerance = 1e-6);

/// Moves and scales `mesh` so that its bounding box is centred at the origin
/// with diagonal 1. Returns the old centre and diagonal (p_nocs = (p - centre) / diag).
/// Throws InputError (prefixed with `what`) for a mesh with zero extent.
void NormalizeToNocs(TriangleMesh* mesh, const std::string& what, Vec3d* centre, double* diag);

/// Double-precision bounding box of the vertices.
void BoundsD(const std::vector<Vec3f>& vertices, Vec3d* lo, Vec3d* hi);

}  // namespace rbpsim::shapes
