#pragma once
// Internal to rbpsim_renderer: the convex hull of an object's projected bbox
// corners, used by the amodal pass to skip the pixels of the object's screen
// box that its bbox (and so the object) cannot cover.

#include <vector>

#include "core/types.h"

namespace rbpsim::renderer {

// Convex hull (counter-clockwise in image coordinates, Andrew's monotone
// chain) of a few points; fewer than 3 distinct points give a degenerate hull
// that HullTest does not prune with.
std::vector<Vec2d> ConvexHull(std::vector<Vec2d> pts);

// The hull as edge lines n . p + c >= 0 inside, |n| = 1, so the test per
// pixel is a few multiply-adds. A pixel centre passes within 1 pixel of the
// hull (a margin for float rounding of the projection; the ray decides).
struct HullTest {
  std::vector<Vec3d> edges;  // (nx, ny, c)
  explicit HullTest(const std::vector<Vec2d>& hull);
  bool Inside(int u, int v) const;
  // The pixels u in [u_begin, u_end) of row v that pass Inside, as [*lo, *hi]
  // (empty when *lo > *hi). Each edge test is monotone in u (rounding is
  // monotone), so they form one interval: the edges give it up to rounding,
  // widened by a pixel, and Inside trims it to the exact one. Same set as
  // calling Inside per pixel, at a few calls per row.
  void RowSpan(int v, int u_begin, int u_end, int* lo, int* hi) const;
};

}  // namespace rbpsim::renderer
