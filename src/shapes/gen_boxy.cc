// Camera and laptop: subdivided boxes plus (camera) a revolved lens barrel.
// The width along z is 1; generate.cc normalizes. Parameter meanings:
// param_space.cc.

#include <cmath>
#include <utility>
#include <vector>

#include "shapes/generators_internal.h"

namespace rbpsim::shapes::internal {
namespace {

// How far a part's face stays from a coplanar face of another part it
// touches (width units, before normalization): far above float rounding
// (~3e-8 here) and Embree's hit-distance error, far below a pixel.
constexpr double kInset = 1e-3;

}  // namespace

BuiltMesh BuildCamera(const CameraParams& p, double res) {
  const double depth = p.body_depth, height = p.body_height;
  const double lens_r = p.lens_radius * height, lens_len = p.lens_length;
  const double lens_z = p.lens_offset_z, grip_w = p.grip_width, grip_d = p.grip_depth;
  const double hump_h = p.hump_height, hump_w = p.hump_width;
  const double front_ratio = p.lens_front_ratio;
  const double bury = 0.02;  // parts overlap the body by this much
  BuiltMesh m;
  AddBox({-depth / 2, -height / 2, -0.5}, {depth / 2, height / 2, 0.5},
         {Scaled(6, res, 2), Scaled(8, res, 2), Scaled(10, res, 2)}, kPartBody, &m);

  // Lens barrel: profile along s (the revolution axis), then s -> +x.
  const double lens_y = -0.05 * height;
  const double s0 = depth / 2 - bury, s1 = depth / 2 + lens_len, s_ring = s0 + 0.6 * (s1 - s0);
  Profile pr;
  pr.Start({0, s0});
  pr.LineTo({lens_r, s0}, Scaled(3, res, 1));
  pr.LineTo({lens_r, s_ring}, Scaled(6, res, 2));
  pr.LineTo({lens_r * front_ratio, s_ring}, 1);
  pr.LineTo({lens_r * front_ratio, s1}, Scaled(3, res, 1));
  pr.LineTo({lens_r * 0.8, s1}, Scaled(2, res, 1));
  pr.LineTo({lens_r * 0.8, s1 - 0.03}, 1);
  pr.LineTo({0, s1 - 0.03}, Scaled(3, res, 2));
  AddRevolution(pr, Scaled(32, res, 8), kPartLens, &m, [&](const Vec3d& v) {
    return Vec3d(v.y(), lens_y - v.x(), lens_z + v.z());  // rotation taking +y to +x
  });

  // Grip on the front face at +z. Its +z and bottom faces stop kInset short
  // of the body's (z = 1/2, y = -height/2): where the grip is buried in the
  // body, coincident faces of two parts would let the ray caster's traversal
  // pick the part label (issue 19).
  AddBox({depth / 2 - bury, -height / 2 + kInset, 0.5 - grip_w},
         {depth / 2 + grip_d, 0.35 * height, 0.5 - kInset},
         {Scaled(2, res, 1), Scaled(6, res, 2), Scaled(3, res, 1)}, kPartGrip, &m);

  // Viewfinder hump above the lens, tapering toward the top.
  const double y0 = height / 2 - bury, y1 = height / 2 + hump_h;
  AddBox({-depth / 2 + 0.02, y0, lens_z - hump_w / 2}, {0.8 * depth / 2, y1, lens_z + hump_w / 2},
         {Scaled(3, res, 1), Scaled(2, res, 1), Scaled(3, res, 1)}, kPartViewfinder, &m,
         [&](const Vec3d& v) {
           const double t = (v.y() - y0) / (y1 - y0);
           return Vec3d(v.x() * (1 - 0.3 * t), v.y(), lens_z + (v.z() - lens_z) * (1 - 0.4 * t));
         });

  // Shutter button on top of the grip.
  Profile button;
  button.Start({0, height / 2 - bury});
  button.LineTo({0.04, height / 2 - bury}, 1);
  button.LineTo({0.04, height / 2 + 0.03}, Scaled(2, res, 1));
  button.LineTo({0, height / 2 + 0.03}, 1);
  AddRevolution(button, Scaled(12, res, 6), kPartViewfinder, &m, [&](const Vec3d& v) {
    return Vec3d(v.x() + 0.25 * depth, v.y(), v.z() + 0.5 - grip_w / 2);
  });
  return m;
}

namespace {

// Hinge filler: a prism along z (|z| <= 1/2 - kInset) around the hinge axis whose
// section is the arc of radius `radius` from polar angle `beta` to
// 270 deg - `beta`, closed by the chord across the quadrant {x > 0, y < 0}.
// No vertex lies in that open quadrant, so the part-free rule of deform.cc
// (base iff x > hinge.x and y < hinge.y) still labels every vertex right,
// while the chord passes the hinge at radius * cos(45 deg + beta) and so
// covers the base's and the lid's hinge corners (at gap * sqrt(2)).
void AddHingeFiller(double radius, double beta, int arc_segments, uint8_t part, BuiltMesh* out) {
  const double t0 = beta, t1 = 1.5 * M_PI - beta;
  const int m = arc_segments + 1;  // section vertices, convex, counter-clockwise
  std::vector<Vec3d> v;
  // The caps stop kInset short of the boxes' end faces (z = +-1/2), which
  // they would otherwise overlap in the base's plane: coincident faces of
  // two parts (issue 19). The uncovered kInset of slit at each end is
  // narrower than any pixel.
  for (double z : {-0.5 + kInset, 0.5 - kInset}) {
    for (int i = 0; i < m; ++i) {
      const double t = t0 + (t1 - t0) * i / arc_segments;
      v.emplace_back(radius * std::cos(t), radius * std::sin(t), z);
    }
  }
  std::vector<Vec3i> f;
  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    f.emplace_back(i, j, m + j);
    f.emplace_back(i, m + j, m + i);
  }
  for (int k = 1; k + 1 < m; ++k) {
    f.emplace_back(m, m + k, m + k + 1);  // z = 1/2 - kInset, normal +z
    f.emplace_back(0, k + 1, k);          // z = kInset - 1/2, normal -z
  }
  out->AppendShell(std::move(v), std::move(f), part);
}

}  // namespace

BuiltMesh BuildLaptop(const LaptopParams& p, double res, BuildArticulation* art) {
  const double depth = p.base_depth, base_t = p.base_thickness;
  const double lid_len = p.lid_length * depth, lid_t = p.lid_thickness;
  const double angle = p.opening_angle_deg * M_PI / 180.0;
  // The hinge is the z axis. A small gap keeps the base strictly in
  // {x > 0, y < 0} and the lid strictly outside it for angles in [0, pi]
  // (shape_instance.h, Articulation).
  const double gap = 0.0005;
  BuiltMesh m;
  const Vec3d base_lo(gap, -gap - base_t, -0.5), base_hi(gap + depth, -gap, 0.5);
  const Vec3i n(Scaled(12, res, 2), Scaled(1, res, 1), Scaled(16, res, 2));
  AddBox(base_lo, base_hi, n, kPartBody, &m);
  const double c = std::cos(angle), s = std::sin(angle);
  auto rotate = [c, s](const Vec3d& v) {
    return Vec3d(v.x() * c - v.y() * s, v.x() * s + v.y() * c, v.z());
  };
  // Without a filler the gap is a slit along the hinge that rays at grazing
  // views pass through (a background line between base and lid). The filler
  // is part of the lid, so A2 turns it rigidly about its own axis and it
  // keeps plugging the slit at every opening. Radius 0.0025 puts the chord at
  // 0.0015 > gap * sqrt(2) from the hinge and keeps the filler inside the
  // bounds of base and lid boxes for openings of 17 to 177 degrees (the lid
  // is at least 0.010 thick), so those boxes still bound the whole mesh.
  // It is built in the base's frame (the chord faces the base whatever the
  // opening), so its vertices avoid the base quadrant as generated.
  AddHingeFiller(0.0025, 8.0 * M_PI / 180.0, Scaled(8, res, 6), kPartLid, &m);
  const Vec3d lid_lo(gap, gap, -0.5), lid_hi(gap + lid_len, gap + lid_t, 0.5);
  AddBox(lid_lo, lid_hi, n, kPartLid, &m, rotate);
  art->hinge = Vec3d::Zero();
  art->opening_angle = angle;
  art->base_lo = base_lo;
  art->base_hi = base_hi;
  for (int i = 0; i < 8; ++i) {
    const Vec3d corner((i & 1) ? lid_hi.x() : lid_lo.x(), (i & 2) ? lid_hi.y() : lid_lo.y(),
                       (i & 4) ? lid_hi.z() : lid_lo.z());
    art->lid_corners[i] = rotate(corner);
  }
  return m;
}

}  // namespace rbpsim::shapes::internal
