#pragma once
// Synthetic training inputs for the tests of src/pose's trainer and losses:
// box-shaped clouds with exact NOCS and pose, box priors and a tiny network.
// Seeded and torch-free (TrainSample, NetConfig and the priors are plain data).

#include <vector>

#include "core/category.h"
#include "core/draw_vector.h"
#include "core/rng.h"
#include "pose/net_config.h"
#include "pose/sample_source.h"
#include "pose/trainer.h"

namespace rbpsim::testing {

/// A rotation uniform over SO(3): a normalised Gaussian quaternion.
inline Mat3d RandomRotation(Rng& rng) {
  const Eigen::Vector4d c = DrawVector<4>([&] { return rng.Normal(); });
  const Eigen::Quaterniond q(c[0], c[1], c[2], c[3]);
  return q.normalized().toRotationMatrix();
}

/// `n` points on the surface of the box ±s/2 (faces drawn by area), canonical frame.
inline Points3f BoxSurface(const Vec3d& s, int n, Rng& rng) {
  Points3f p(n, 3);
  const double ax = s.y() * s.z(), ay = s.x() * s.z(), az = s.x() * s.y();
  for (int i = 0; i < n; ++i) {
    Vec3d q = DrawVector<3>([&] { return rng.Uniform(-0.5, 0.5); }).cwiseProduct(s);
    const double r = rng.Uniform(0, ax + ay + az);
    const double sign = rng.Bernoulli(0.5) ? 0.5 : -0.5;
    const int axis = r < ax ? 0 : (r < ax + ay ? 1 : 2);
    q[axis] = sign * s[axis];
    p.row(i) = q.cast<float>().transpose();
  }
  return p;
}

/// An object of category `c`: `n` points of a box of about its mean size in
/// front of the camera, with exact NOCS, pose and a 128-point model.
inline pose::TrainSample BoxSample(Category c, int n, Rng& rng) {
  pose::TrainSample s;
  s.object.category = c;
  Box9D box;
  box.size = MeanSizeReal(c) * rng.Uniform(0.9, 1.1);
  // One fixed order of draws, whatever the compiler (DrawVector).
  const double tz = rng.Uniform(0.6, 0.9);
  const Eigen::Vector2d txy = DrawVector<2>([&] { return rng.Uniform(-0.1, 0.1); });
  box.camera_from_object = Pose::FromRt(RandomRotation(rng), Vec3d(txy.x(), txy.y(), tz));
  const Points3f pc = BoxSurface(box.size, n, rng);
  s.object.points.resize(n, 3);
  s.object.nocs.resize(n, 3);
  const double scale = box.size.norm();
  for (int i = 0; i < n; ++i) {
    const Vec3d q = pc.row(i).cast<double>().transpose();
    s.object.points.row(i) = (box.camera_from_object * q).cast<float>().transpose();
    s.object.nocs.row(i) = (q / scale + Vec3d::Constant(0.5)).cast<float>().transpose();
  }
  s.model = BoxSurface(box.size / scale, 128, rng);
  s.object.gt = box;
  return s;
}

/// A network small enough to train in a test (128 points, narrow layers).
inline pose::NetConfig TinyNet() {
  pose::NetConfig c = pose::NetConfig::Cpu();
  c.preset = "custom";
  c.num_points = 128;
  c.prior_points = 128;
  c.encoder = {16, 16, 32, 32, 64};
  c.head = {64, 32, 32};
  c.face_block = {32, 32, 32};
  c.face_hidden = 16;
  c.face_decoder = {32, 32};
  c.prior_hidden = {32, 32};
  return c;
}

/// One prior per category: `m` points on its mean-size box, scaled to unit diagonal.
inline std::vector<pose::CategoryPriorData> BoxPriors(int m) {
  std::vector<pose::CategoryPriorData> p;
  Rng rng(5);
  for (Category c : kAllCategories) {
    const Vec3d s = MeanSizeReal(c);
    p.push_back({BoxSurface(s / s.norm(), m, rng)});
  }
  return p;
}

}  // namespace rbpsim::testing
