// Bottle, bowl, can and mug: profiles revolved about the y axis (the mug adds
// a handle tube toward +x). Parameter meanings: param_space.cc. Heights are
// 1 (bottle, can, mug) or the rim radius is 1 (bowl); generate.cc normalizes.

#include <algorithm>
#include <cmath>

#include "shapes/generators_internal.h"

namespace rbpsim::shapes::internal {
namespace {

int Segments(double res) { return Scaled(24, res, 8); }

}  // namespace

BuiltMesh BuildBottle(const BottleParams& p, double res) {
  const double body_r = p.body_radius, shoulder_y = p.shoulder_y;
  const double neck_r = p.neck_radius * body_r, neck_len = p.neck_length;
  const double k = p.shoulder_exponent, fillet = p.base_fillet * body_r;
  const double cap_r = p.cap_radius * neck_r;
  const double cap_h = 0.04;
  const double neck_y = 1.0 - cap_h - neck_len;
  Profile pr;
  pr.Start({0, 0});
  pr.LineTo({body_r - fillet, 0}, Scaled(4, res, 2));
  pr.CurveTo(
      [&](double t) {
        const double a = t * M_PI / 2;
        return Vec2d(body_r - fillet + fillet * std::sin(a), fillet - fillet * std::cos(a));
      },
      Scaled(4, res, 2));
  pr.LineTo({body_r, shoulder_y}, Scaled(10, res, 3));
  pr.CurveTo(
      [&](double t) {
        const double c = std::max(0.0, std::cos(t * M_PI / 2));
        return Vec2d(neck_r + (body_r - neck_r) * std::pow(c, k),
                     shoulder_y + (neck_y - shoulder_y) * t);
      },
      Scaled(10, res, 4));
  pr.LineTo({neck_r, 1.0 - cap_h}, Scaled(4, res, 2));
  pr.LineTo({cap_r, 1.0 - cap_h}, 1);
  pr.LineTo({cap_r, 1.0}, Scaled(2, res, 1));
  pr.LineTo({0, 1.0}, Scaled(3, res, 2));
  BuiltMesh m;
  AddRevolution(pr, Segments(res), kPartBody, &m);
  return m;
}

BuiltMesh BuildBowl(const BowlParams& p, double res) {
  const double h = p.height, rf = p.foot_radius, fh = p.foot_height, th = p.wall_thickness;
  const double q = p.wall_exponent;
  const double fw = 0.06;  // foot ring width / rim radius
  auto outer = [&](double t) {
    const double phi = std::clamp(t, 0.0, 1.0) * M_PI / 2;
    return Vec2d(rf + (1.0 - rf) * std::pow(std::sin(phi), q), fh + (h - fh) * (1 - std::cos(phi)));
  };
  // Inner wall: the outer wall offset by the thickness along its inward normal.
  auto inner = [&](double t) {
    const double e = 1e-4;
    const Vec2d tangent = outer(std::min(1.0, t + e)) - outer(std::max(0.0, t - e));
    const Vec2d normal = Vec2d(-tangent.y(), tangent.x()).normalized();
    return Vec2d(outer(t) + th * normal);
  };
  Profile pr;
  pr.Start({0, fh * 0.5});
  pr.LineTo({rf - fw, fh * 0.5}, Scaled(4, res, 2));
  pr.LineTo({rf - fw, 0}, 1);
  pr.LineTo({rf, 0}, 1);
  pr.LineTo({rf, fh}, 1);
  pr.CurveTo(outer, Scaled(16, res, 5));
  const Vec2d rim_centre = 0.5 * (outer(1.0) + inner(1.0));
  const double rho = 0.5 * (outer(1.0) - inner(1.0)).norm();
  pr.CurveTo(
      [&](double t) {
        return Vec2d(rim_centre + rho * Vec2d(std::cos(t * M_PI), std::sin(t * M_PI)));
      },
      Scaled(6, res, 3));
  pr.CurveTo([&](double t) { return inner(1.0 - t); }, Scaled(16, res, 5));
  pr.LineTo({0, fh + th}, Scaled(5, res, 2));
  BuiltMesh m;
  AddRevolution(pr, Segments(res) + Scaled(8, res, 0), kPartBody, &m);
  return m;
}

BuiltMesh BuildCan(const CanParams& p, double res) {
  const double r = p.radius, taper_h = p.bottom_taper_height;
  const double rb = r * (1 - p.bottom_taper_inset), neck_h = p.neck_height;
  const double rn = r * (1 - p.neck_inset), rim_h = p.rim_height, recess = p.lid_recess;
  const double rim_w = 0.05 * r;
  Profile pr;
  pr.Start({0, 0.01});
  pr.LineTo({rb * 0.9, 0.0}, Scaled(4, res, 2));
  pr.LineTo({rb, 0.0}, 1);
  pr.LineTo({r, taper_h}, Scaled(2, res, 1));
  pr.LineTo({r, 1.0 - rim_h - neck_h}, Scaled(14, res, 4));
  pr.LineTo({rn, 1.0 - rim_h}, Scaled(2, res, 1));
  pr.LineTo({rn, 1.0}, 1);
  pr.LineTo({rn - rim_w, 1.0}, 1);
  pr.LineTo({rn - rim_w, 1.0 - recess}, 1);
  pr.LineTo({0, 1.0 - recess}, Scaled(4, res, 2));
  BuiltMesh m;
  AddRevolution(pr, Segments(res), kPartBody, &m);
  return m;
}

BuiltMesh BuildMug(const MugParams& p, double res) {
  const double r_top = p.radius, r_bottom = p.radius * p.taper, th = p.wall_thickness;
  const double reach = p.handle_reach, span = p.handle_span, yc = p.handle_center_y;
  const double tube_r = p.handle_radius, aspect = p.handle_aspect;
  const double bottom = p.bottom_thickness;
  auto wall = [&](double y) { return r_bottom + (r_top - r_bottom) * y; };  // outer radius at y
  Profile pr;
  pr.Start({0, 0});
  pr.LineTo({wall(0.0) - 0.03, 0}, Scaled(5, res, 2));
  pr.LineTo({wall(0.03), 0.03}, 1);
  pr.LineTo({r_top, 1.0}, Scaled(14, res, 4));
  const Vec2d rim_centre(r_top - th / 2, 1.0);
  pr.CurveTo(
      [&](double t) {
        return Vec2d(rim_centre + th / 2 * Vec2d(std::cos(t * M_PI), std::sin(t * M_PI)));
      },
      Scaled(5, res, 3));
  pr.LineTo({wall(bottom) - th, bottom}, Scaled(14, res, 4));
  pr.LineTo({0, bottom}, Scaled(5, res, 2));
  BuiltMesh m;
  AddRevolution(pr, Segments(res) + Scaled(8, res, 0), kPartBody, &m);

  // Handle: half ellipse in the xy plane beyond the wall, with straight ends
  // buried half a wall thickness deep, so its caps sit inside the wall.
  const double y_top = yc + span / 2, y_bottom = yc - span / 2, bury = th / 2;
  const double x0 = std::max(wall(y_top), wall(y_bottom));
  std::vector<Vec3d> path;
  path.emplace_back(wall(y_top) - bury, y_top, 0);
  const int n = Scaled(16, res, 6);
  for (int i = 0; i <= n; ++i) {
    const double phi = M_PI / 2 - M_PI * i / n;
    path.emplace_back(x0 + reach * std::cos(phi), yc + span / 2 * std::sin(phi), 0);
  }
  path.emplace_back(wall(y_bottom) - bury, y_bottom, 0);
  AddPlanarTube(path, tube_r, tube_r * aspect, Scaled(12, res, 6), kPartHandle, &m);
  return m;
}

}  // namespace rbpsim::shapes::internal
