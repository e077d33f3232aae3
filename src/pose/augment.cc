#include "pose/augment.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/draw_vector.h"
#include "core/error.h"

namespace rbpsim::pose {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Observed points whose centred NOCS lies within this margin of the unit cube
// belong to the object (others are mask bleed and do not size the box).
constexpr double kNocsInside = 0.02;

// A map of canonical metric coordinates (centred object frame, metres) applied
// to the observed points, the NOCS points and the model points of one sample;
// `new_size` is the tight box of the mapped object.
template <typename Map>
void ApplyCanonicalMap(TrainSample* s, const Map& map, const Vec3d& new_size) {
  Box9D& box = *s->object.gt;
  const Mat3d& R = box.camera_from_object.R;
  const Vec3d& t = box.camera_from_object.t;
  const double old_scale = box.size.norm(), new_scale = new_size.norm();
  Points3f& P = s->object.points;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const Vec3d pc = R.transpose() * (P.row(i).cast<double>().transpose() - t);
    const Vec3d q = map(pc);
    P.row(i) = (R * q + t).cast<float>().transpose();
  }
  Points3f& nocs = s->object.nocs;
  for (Eigen::Index i = 0; i < nocs.rows(); ++i) {
    const Vec3d c = nocs.row(i).cast<double>().transpose() - Vec3d::Constant(0.5);
    const Vec3d q = map(Vec3d(c * old_scale));
    nocs.row(i) = (q / new_scale + Vec3d::Constant(0.5)).cast<float>().transpose();
  }
  for (Eigen::Index i = 0; i < s->model.rows(); ++i) {
    const Vec3d c = s->model.row(i).cast<double>().transpose();
    const Vec3d q = map(Vec3d(c * old_scale));
    s->model.row(i) = (q / new_scale).cast<float>().transpose();
  }
  box.size = new_size;
}

bool YSymmetricSample(const ObjectSample& o) {
  return IsYSymmetric(o.category) || (o.category == Category::kMug && !o.handle_visible);
}

void ShapeAugment(const AugmentOptions& opt, TrainSample* s, Rng& rng) {
  ObjectSample& o = s->object;
  const bool laptop = o.category == Category::kLaptop;
  if (laptop && opt.shape == shapes::DeformMode::kNonLinear && !s->articulation.valid) return;
  const shapes::DeformationRecord record =
      shapes::SampleDeformation(o.category, opt.shape, opt.deform, rng);
  Box9D& box = *o.gt;
  const Mat3d& R = box.camera_from_object.R;
  const Vec3d& t = box.camera_from_object.t;
  const shapes::Articulation* art = s->articulation.valid ? &s->articulation : nullptr;
  const Vec3d old_size = box.size;
  // Observed points in the centred object frame, with their NOCS when known.
  Points3f pc(o.points.rows(), 3);
  for (Eigen::Index i = 0; i < pc.rows(); ++i) {
    pc.row(i) = (R.transpose() * (o.points.row(i).cast<double>().transpose() - t))
                    .cast<float>()
                    .transpose();
  }
  Vec3d size = old_size;
  shapes::DeformPointCloud(record, &pc, &o.nocs, &size, art, nullptr, opt.deform);
  for (Eigen::Index i = 0; i < pc.rows(); ++i) {
    o.points.row(i) = (R * pc.row(i).cast<double>().transpose() + t).cast<float>().transpose();
  }
  if (s->model.rows() > 0) {
    Points3f mp = s->model * static_cast<float>(old_size.norm());
    Points3f mn = s->model.array() + 0.5f;
    Vec3d msize = old_size;
    shapes::DeformPointCloud(record, &mp, &mn, &msize, art, nullptr, opt.deform);
    s->model = mn.array() - 0.5f;
  }
  box.size = size;
}

}  // namespace

AugmentOptions AugmentOptions::None() {
  AugmentOptions o;
  o.p_scale = o.p_rigid = o.p_box_cage = o.p_noise = o.p_shape = 0.0;
  o.shape = shapes::DeformMode::kNone;
  return o;
}

void AugmentOptions::Check() const {
  for (double p : {p_scale, p_rigid, p_box_cage, p_noise, p_shape}) {
    if (!(p >= 0.0 && p <= 1.0)) ThrowInputError("augmentation probability {} outside [0, 1]", p);
  }
  if (!(scale_lo > 0 && scale_lo <= scale_hi))
    ThrowInputError("augmentation scale range [{}, {}] is empty", scale_lo, scale_hi);
  if (!(cage_lo > 0 && cage_lo <= cage_hi))
    ThrowInputError("augmentation cage range [{}, {}] is empty", cage_lo, cage_hi);
  if (!(rigid_angle_deg >= 0 && rigid_shift_m >= 0 && noise_sigma_m >= 0)) {
    ThrowInputError("augmentation magnitudes must be non-negative");
  }
  deform.Check();
}

void Augment(const AugmentOptions& opt, TrainSample* s, Rng& rng) {
  ObjectSample& o = s->object;
  RBPSIM_CHECK(o.gt.has_value());
  Box9D& box = *o.gt;
  const bool do_shape = rng.Bernoulli(opt.p_shape) && opt.shape != shapes::DeformMode::kNone;
  if (do_shape) ShapeAugment(opt, s, rng);

  if (rng.Bernoulli(opt.p_scale)) {
    // DrawVector: the draws in a fixed order, whatever the compiler.
    Vec3d e = DrawVector<3>([&] { return rng.Uniform(opt.scale_lo, opt.scale_hi); });
    if (YSymmetricSample(o)) e.x() = e.z() = 0.5 * (e.x() + e.z());
    ApplyCanonicalMap(
        s, [&](const Vec3d& p) { return Vec3d(p.cwiseProduct(e)); }, box.size.cwiseProduct(e));
  }

  if (rng.Bernoulli(opt.p_rigid)) {
    const double a = opt.rigid_angle_deg * kPi / 180.0;
    const double ax = rng.Uniform(-a, a), ay = rng.Uniform(-a, a), az = rng.Uniform(-a, a);
    const Mat3d Rm = AxisAngle(Vec3d::UnitZ(), az) * AxisAngle(Vec3d::UnitY(), ay) *
                     AxisAngle(Vec3d::UnitX(), ax);
    const double d = opt.rigid_shift_m;
    const Vec3d dt = DrawVector<3>([&] { return rng.Uniform(-d, d); });
    const Vec3d t = box.camera_from_object.t;
    for (Eigen::Index i = 0; i < o.points.rows(); ++i) {
      const Vec3d p = o.points.row(i).cast<double>().transpose();
      o.points.row(i) = (Rm * (p - t) + t + dt).cast<float>().transpose();
    }
    box.camera_from_object = Pose::FromRt(Rm * box.camera_from_object.R, t + dt);
  }

  const bool cage_category = o.category == Category::kBowl || o.category == Category::kMug;
  if (rng.Bernoulli(opt.p_box_cage) && cage_category) {
    const double up = rng.Uniform(opt.cage_lo, opt.cage_hi),
                 down = rng.Uniform(opt.cage_lo, opt.cage_hi);
    const double sy = box.size.y();
    auto map = [&](const Vec3d& p) {
      const double f = (p.y() + sy / 2) / sy * (up - down) + down;
      return Vec3d(p.x() * f, p.y(), p.z() * f);
    };
    // Size as the released code recomputes it (2 max|x|, 2 max|z| of the
    // deformed model), here over the model and the observed NOCS points so
    // that every point stays inside the new box; without either, the box
    // scales by the largest factor.
    double mx = 0, mz = 0;
    auto extend = [&](const Vec3d& c) {
      const Vec3d q = map(Vec3d(c * box.size.norm()));
      mx = std::max(mx, std::abs(q.x()));
      mz = std::max(mz, std::abs(q.z()));
    };
    for (Eigen::Index i = 0; i < s->model.rows(); ++i)
      extend(s->model.row(i).cast<double>().transpose());
    for (Eigen::Index i = 0; i < o.nocs.rows(); ++i) {
      const Vec3d c = o.nocs.row(i).cast<double>().transpose() - Vec3d::Constant(0.5);
      if ((c.cwiseAbs().array() <= 0.5 + kNocsInside).all()) extend(c);
    }
    Vec3d size(2 * mx, sy, 2 * mz);
    if (mx == 0 || mz == 0) {
      const double f = std::max(up, down);
      size = Vec3d(box.size.x() * f, sy, box.size.z() * f);
    }
    ApplyCanonicalMap(s, map, size);
  }

  if (rng.Bernoulli(opt.p_noise)) {
    for (Eigen::Index i = 0; i < o.points.rows(); ++i) {
      for (int k = 0; k < 3; ++k)
        o.points(i, k) += static_cast<float>(rng.Normal(0.0, opt.noise_sigma_m));
    }
  }
}

void ResamplePoints(TrainSample* s, int n, Rng& rng) {
  ObjectSample& o = s->object;
  const int64_t have = o.points.rows();
  RBPSIM_CHECK(have > 0);
  RBPSIM_CHECK(n > 0);
  std::vector<int64_t> idx(static_cast<size_t>(have));
  std::iota(idx.begin(), idx.end(), 0);
  // Partial Fisher-Yates for the first min(n, have), then draws with replacement.
  const int64_t k = std::min<int64_t>(n, have);
  for (int64_t i = 0; i < k; ++i) std::swap(idx[i], idx[rng.UniformInt(i, have - 1)]);
  idx.resize(static_cast<size_t>(k));
  while (static_cast<int64_t>(idx.size()) < n) idx.push_back(rng.UniformInt(0, have - 1));
  Points3f p(n, 3), c(o.nocs.rows() ? n : 0, 3);
  for (int i = 0; i < n; ++i) {
    p.row(i) = o.points.row(idx[i]);
    if (o.nocs.rows()) c.row(i) = o.nocs.row(idx[i]);
  }
  o.points = std::move(p);
  o.nocs = std::move(c);
}

}  // namespace rbpsim::pose
