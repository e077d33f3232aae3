#pragma once
// Building blocks of the procedural generators: closed shells made by
// revolving a profile, by subdividing a box and by sweeping a tube. Each
// builder appends one closed, consistently oriented shell; AppendShell flips
// a shell whose signed volume is negative, so every shell faces outward.
// Geometry is built in double and converted to float once, after
// normalization. The tessellation counts never depend on the shape
// parameters, so instances of one category at one resolution share their
// topology (vertex i means the same surface point everywhere): the shape
// priors use that correspondence (priors.h).

#include <cstdint>
#include <functional>
#include <vector>

#include "core/types.h"

namespace rbpsim::shapes::internal {

struct BuiltMesh {
  std::vector<Vec3d> vertices;
  std::vector<Vec3i> faces;
  std::vector<uint8_t> face_part;

  /// Appends a closed shell, flipping it to outward orientation if needed.
  void AppendShell(std::vector<Vec3d> vertices, std::vector<Vec3i> faces, uint8_t part);
};

/// A profile in the (r, h) half plane, r >= 0, built section by section.
/// The first and last points must lie on the axis (r = 0); they become poles.
class Profile {
 public:
  void Start(const Vec2d& p) { points_.push_back(p); }
  /// Straight segment to `p`, split into `n` pieces.
  void LineTo(const Vec2d& p, int n);
  /// Curve c(t) for t in (0, 1], sampled at n points (c(0) must be the current end).
  void CurveTo(const std::function<Vec2d(double)>& c, int n);
  const std::vector<Vec2d>& points() const { return points_; }

 private:
  std::vector<Vec2d> points_;
};

/// Revolves `profile` about the y axis with `segments` around; vertex (r, h)
/// at angle phi is (r cos phi, h, r sin phi), phi = 0 on +x. `place` maps each
/// point afterwards (e.g. to put a lens axis along +x).
void AddRevolution(const Profile& profile, int segments, uint8_t part, BuiltMesh* out,
                   const std::function<Vec3d(const Vec3d&)>& place = nullptr);

/// Axis-aligned box [lo, hi] with n[i] subdivisions along axis i (shared
/// vertices on the edges, so it is closed). `place` maps each vertex.
void AddBox(const Vec3d& lo, const Vec3d& hi, const Vec3i& n, uint8_t part, BuiltMesh* out,
            const std::function<Vec3d(const Vec3d&)>& place = nullptr);

/// Tube along a planar path in the xy plane (z = path z), elliptic cross
/// section: radius `r_plane` in the xy plane, `r_z` along z, `segments`
/// around, with flat caps at both ends.
void AddPlanarTube(const std::vector<Vec3d>& path, double r_plane, double r_z, int segments,
                   uint8_t part, BuiltMesh* out);

/// Integer count scaled by a resolution factor, at least `min_count`.
int Scaled(double base, double res, int min_count);

}  // namespace rbpsim::shapes::internal
