// Convex hull and per-row hull spans for the amodal pass (screen_hull.h).

#include "renderer/screen_hull.h"

#include <algorithm>
#include <cmath>

namespace rbpsim::renderer {

// Convex hull (counter-clockwise in image coordinates, Andrew's monotone
// chain) of a few points; fewer than 3 distinct points give a degenerate hull
// that HullTest does not prune with.
std::vector<Vec2d> ConvexHull(std::vector<Vec2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Vec2d& a, const Vec2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Vec2d& o, const Vec2d& a, const Vec2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Vec2d> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
  return hull;
}

HullTest::HullTest(const std::vector<Vec2d>& hull) {
  if (hull.size() < 3) return;  // degenerate: no pruning
  for (size_t i = 0; i < hull.size(); ++i) {
    const Vec2d& a = hull[i];
    const Vec2d e = hull[(i + 1) % hull.size()] - a;
    const double len = e.norm();
    if (!(len > 0.0)) continue;
    const Vec2d n(-e.y() / len, e.x() / len);
    edges.emplace_back(n.x(), n.y(), -n.dot(a));
  }
}

bool HullTest::Inside(int u, int v) const {
  for (const Vec3d& e : edges) {
    if (e.x() * u + e.y() * v + e.z() < -1.0) return false;
  }
  return true;
}

void HullTest::RowSpan(int v, int u_begin, int u_end, int* lo, int* hi) const {
  double a = u_begin - 1.0, b = u_end;
  for (const Vec3d& e : edges) {
    const double rest = -1.0 - (e.y() * v + e.z());  // inside: e.x * u >= rest
    if (e.x() > 0.0) {
      a = std::max(a, std::ceil(rest / e.x()) - 1.0);
    } else if (e.x() < 0.0) {
      b = std::min(b, std::floor(rest / e.x()) + 1.0);
    } else if (rest > 0.0) {
      a = b;  // this edge rejects the whole row
    }
  }
  *lo = static_cast<int>(std::max<double>(a, u_begin));
  *hi = static_cast<int>(std::min<double>(b, u_end - 1));
  while (*lo <= *hi && !Inside(*lo, v)) ++*lo;
  while (*hi >= *lo && !Inside(*hi, v)) --*hi;
}

}  // namespace rbpsim::renderer
