// Camera and laptop: subdivided boxes plus (camera) a revolved lens barrel.
// The width along z is 1; generate.cc normalizes. Parameter meanings:
// param_space.cc.

#include <cmath>

#include "shapes/generators_internal.h"

namespace rbpsim::shapes::internal {

BuiltMesh BuildCamera(const std::vector<double>& p, double res) {
  const double depth = p[0], height = p[1], lens_r = p[2] * height, lens_len = p[3];
  const double lens_z = p[4], grip_w = p[5], grip_d = p[6], hump_h = p[7], hump_w = p[8];
  const double front_ratio = p[9];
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

  // Grip on the front face at +z.
  AddBox({depth / 2 - bury, -height / 2, 0.5 - grip_w}, {depth / 2 + grip_d, 0.35 * height, 0.5},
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

BuiltMesh BuildLaptop(const std::vector<double>& p, double res, BuildArticulation* art) {
  const double depth = p[0], base_t = p[1], lid_len = p[2] * depth, lid_t = p[3];
  const double angle = p[4] * M_PI / 180.0;
  // The hinge is the z axis. A small gap keeps the base strictly in
  // {x > 0, y < 0} and the lid strictly outside it for angles in [0, pi]
  // (shape_instance.h, Articulation).
  const double gap = 0.003;
  BuiltMesh m;
  const Vec3d base_lo(gap, -gap - base_t, -0.5), base_hi(gap + depth, -gap, 0.5);
  const Vec3i n(Scaled(12, res, 2), Scaled(1, res, 1), Scaled(16, res, 2));
  AddBox(base_lo, base_hi, n, kPartBody, &m);
  const double c = std::cos(angle), s = std::sin(angle);
  auto rotate = [c, s](const Vec3d& v) {
    return Vec3d(v.x() * c - v.y() * s, v.x() * s + v.y() * c, v.z());
  };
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
