#include "shapes/deform.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

#include "core/error.h"
#include "shapes/mesh_topology.h"

namespace rbpsim::shapes {
namespace {

constexpr double kDeg = M_PI / 180.0;

void CheckRange(double lo, double hi, const char* what) {
  if (!(lo <= hi) || !std::isfinite(lo) || !std::isfinite(hi)) {
    ThrowInputError("deformation option {}: empty range [{}, {}]", what, lo, hi);
  }
}

// Clamped A2 angle so that the opening stays within the options' bounds.
double ClampLidAngle(double delta, const Articulation& art, const DeformationOptions& o) {
  const double lo = o.min_opening_deg * kDeg - art.opening_angle;
  const double hi = o.max_opening_deg * kDeg - art.opening_angle;
  return std::clamp(delta, std::min(lo, 0.0), std::max(hi, 0.0));
}

Vec3d RotateAboutHinge(const Vec3d& p, const Vec3d& hinge, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  const Vec3d q = p - hinge;
  return hinge + Vec3d(c * q.x() - s * q.y(), s * q.x() + c * q.y(), q.z());
}

bool IsLidByPosition(const Vec3d& p, const Articulation& art) {
  return !(p.x() > art.hinge.x() && p.y() < art.hinge.y());
}

void RequireArticulation(const DeformationRecord& d, const Articulation* art) {
  if (d.kind == DeformKind::kLidRotation && (art == nullptr || !art->valid)) {
    ThrowInputError("lid rotation (A2) needs a laptop with a hinge (articulation)");
  }
}

}  // namespace

DeformMode ParseDeformMode(std::string_view text) {
  std::string s(text);
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (s == "none") return DeformMode::kNone;
  if (s == "linear") return DeformMode::kLinear;
  if (s == "nonlinear" || s == "non-linear") return DeformMode::kNonLinear;
  ThrowInputError("unknown deformation \"{}\" (expected none, linear or nonlinear)", text);
}

void DeformationOptions::Check() const {
  CheckRange(gamma_max_lo, gamma_max_hi, "gamma_max");
  CheckRange(gamma_min_lo, gamma_min_hi, "gamma_min");
  CheckRange(gamma_lo, gamma_hi, "gamma");
  CheckRange(linear_lo, linear_hi, "linear");
  CheckRange(min_opening_deg, max_opening_deg, "opening angle");
  if (gamma_min_lo <= 0 || gamma_lo <= 0 || linear_lo <= 0) {
    ThrowInputError("deformation scales must be positive");
  }
  if (3 * gamma_max_lo <= 2 * gamma_min_hi) {
    ThrowInputError("A1 ranges allow a non-monotone map (need 3 gamma_max > 2 gamma_min)");
  }
  if (!(lid_delta_max_deg >= 0) || min_opening_deg < 0 || max_opening_deg > 180) {
    ThrowInputError("lid rotation range must be >= 0 and openings within [0, 180] degrees");
  }
}

int A1Axis(Category c) { return c == Category::kCamera ? 0 : 1; }

double A1Scale(double gamma_min, double gamma_max, double p_star) {
  return gamma_min + 4.0 * (gamma_max - gamma_min) * p_star * p_star;
}

DeformationRecord SampleDeformation(Category c, DeformMode mode, const DeformationOptions& o,
                                    Rng& rng) {
  o.Check();
  DeformationRecord d;
  d.axis = A1Axis(c);
  switch (mode) {
    case DeformMode::kNone:
      break;
    case DeformMode::kLinear: {
      d.kind = DeformKind::kLinear;
      Vec3d e;
      for (int i = 0; i < 3; ++i) e[i] = rng.Uniform(o.linear_lo, o.linear_hi);
      if (IsYSymmetric(c)) e.x() = e.z() = 0.5 * (e.x() + e.z());
      d.gamma_min = d.gamma_max = e[d.axis];
      d.gamma = e;
      d.gamma[d.axis] = 1.0;
      break;
    }
    case DeformMode::kNonLinear:
      if (c == Category::kLaptop) {
        d.kind = DeformKind::kLidRotation;
        d.lid_angle = rng.Uniform(-o.lid_delta_max_deg, o.lid_delta_max_deg) * kDeg;
      } else {
        d.kind = DeformKind::kNonLinear;
        if (o.a1_ranges == A1Ranges::kPaper) {
          d.gamma_max = rng.Uniform(o.gamma_max_lo, o.gamma_max_hi);
          d.gamma_min = rng.Uniform(o.gamma_min_lo, o.gamma_min_hi);
          const double g = rng.Uniform(o.gamma_lo, o.gamma_hi);
          d.gamma = Vec3d::Constant(g);
        } else {
          d.gamma_max = rng.Uniform(1.1, 1.3);
          d.gamma_min = rng.Uniform(0.7, 0.9);
          d.gamma = Vec3d::Ones();
        }
        d.gamma[d.axis] = 1.0;
      }
      break;
  }
  return d;
}

void CheckDeformation(const DeformationRecord& d) {
  if (d.axis < 0 || d.axis > 2) ThrowInputError("deformation axis {} not in 0-2", d.axis);
  if (!d.gamma.allFinite() || !std::isfinite(d.gamma_min) || !std::isfinite(d.gamma_max) ||
      !std::isfinite(d.lid_angle) || !d.center.allFinite() || !std::isfinite(d.diag)) {
    ThrowInputError("deformation has non-finite values");
  }
  if (d.kind == DeformKind::kLinear || d.kind == DeformKind::kNonLinear) {
    if (!(d.gamma_min > 0 && d.gamma_max > 0 && (d.gamma.array() > 0).all())) {
      ThrowInputError("deformation scales must be positive");
    }
    if (!(3 * d.gamma_max > 2 * d.gamma_min)) {
      ThrowInputError("A1 with gamma_min {} and gamma_max {} is not monotone", d.gamma_min,
                      d.gamma_max);
    }
  }
  if (!(d.diag > 0)) ThrowInputError("deformation diag {} must be > 0", d.diag);
}

Vec3d DeformPoint(const DeformationRecord& d, const Vec3d& extents, const Articulation& art,
                  const Vec3d& p, bool is_lid) {
  switch (d.kind) {
    case DeformKind::kNone:
      return p;
    case DeformKind::kLinear:
    case DeformKind::kNonLinear: {
      Vec3d q = d.gamma.cwiseProduct(p);
      const double p_star = p[d.axis] / extents[d.axis];
      q[d.axis] = A1Scale(d.gamma_min, d.gamma_max, p_star) * p[d.axis];
      return q;
    }
    case DeformKind::kLidRotation:
      return is_lid ? RotateAboutHinge(p, art.hinge, d.lid_angle) : p;
  }
  RBPSIM_CHECK(false);
}

ShapeInstance Deform(const ShapeInstance& in, const DeformationRecord& record,
                     const DeformationOptions& options) {
  CheckDeformation(record);
  if (record.kind == DeformKind::kNone) return in;
  RequireArticulation(record, &in.articulation);
  if (in.face_part.size() != in.mesh.NumFaces()) {
    ThrowInputError("instance has {} faces but {} part labels", in.mesh.NumFaces(),
                    in.face_part.size());
  }
  in.mesh.Validate("deformed instance");
  DeformationRecord d = record;
  if (d.kind == DeformKind::kLidRotation)
    d.lid_angle = ClampLidAngle(d.lid_angle, in.articulation, options);
  Vec3d lo, hi;
  BoundsD(in.mesh.vertices, &lo, &hi);
  const Vec3d extents = hi - lo;
  std::vector<uint8_t> vertex_part(in.mesh.NumVertices(), kPartBody);
  for (size_t i = 0; i < in.mesh.NumFaces(); ++i) {
    for (int k = 0; k < 3; ++k) vertex_part[in.mesh.faces[i][k]] = in.face_part[i];
  }
  std::vector<Vec3d> q(in.mesh.NumVertices());
  for (size_t i = 0; i < q.size(); ++i) {
    q[i] = DeformPoint(d, extents, in.articulation, in.mesh.vertices[i].cast<double>(),
                       vertex_part[i] == kPartLid);
  }
  // Renormalize on the deformed vertices' own bounds.
  Vec3d qlo = Vec3d::Constant(INFINITY), qhi = -qlo;
  for (const Vec3d& x : q) {
    qlo = qlo.cwiseMin(x);
    qhi = qhi.cwiseMax(x);
  }
  d.center = 0.5 * (qlo + qhi);
  d.diag = (qhi - qlo).norm();
  ShapeInstance out = in;
  for (size_t i = 0; i < q.size(); ++i)
    out.mesh.vertices[i] = ((q[i] - d.center) / d.diag).cast<float>();
  Vec3d flo, fhi;
  BoundsD(out.mesh.vertices, &flo, &fhi);
  out.size = (fhi - flo) * d.diag * in.scale;
  out.scale = out.size.norm();
  out.deformation = d;
  if (in.articulation.valid) {
    Articulation& a = out.articulation;
    auto renorm = [&d](const Vec3d& x) { return Vec3d((x - d.center) / d.diag); };
    const double angle = d.kind == DeformKind::kLidRotation ? d.lid_angle : 0.0;
    if (d.kind == DeformKind::kLidRotation) {
      a.opening_angle += angle;
      for (Vec3d& c : a.lid_corners) c = renorm(RotateAboutHinge(c, in.articulation.hinge, angle));
      a.hinge = renorm(a.hinge);
      a.base_lo = renorm(a.base_lo);
      a.base_hi = renorm(a.base_hi);
    } else {
      // A1/linear keep boxes boxes (axis-aligned scaling of our flat parts
      // is only exact for linear); the articulation is dropped otherwise.
      a.valid = d.kind == DeformKind::kLinear;
      Vec3d g = d.gamma;  // linear: per-axis factors
      g[d.axis] = d.gamma_max;
      a.opening_angle =
          std::atan2(g.y() * std::sin(a.opening_angle), g.x() * std::cos(a.opening_angle));
      for (Vec3d& c : a.lid_corners) c = renorm(DeformPoint(d, extents, in.articulation, c, true));
      a.hinge = renorm(DeformPoint(d, extents, in.articulation, a.hinge, false));
      a.base_lo = renorm(DeformPoint(d, extents, in.articulation, a.base_lo, false));
      a.base_hi = renorm(DeformPoint(d, extents, in.articulation, a.base_hi, false));
    }
  }
  return out;
}

DeformationRecord DeformPointCloud(const DeformationRecord& record, Points3f* points,
                                   Points3f* nocs, Vec3d* size, const Articulation* art,
                                   const std::vector<uint8_t>* part,
                                   const DeformationOptions& options) {
  RBPSIM_CHECK(points != nullptr && nocs != nullptr && size != nullptr);
  CheckDeformation(record);
  if (nocs->rows() != 0 && nocs->rows() != points->rows()) {
    ThrowInputError("point cloud has {} points but {} NOCS coordinates", points->rows(),
                    nocs->rows());
  }
  if (part != nullptr && static_cast<Eigen::Index>(part->size()) != points->rows()) {
    ThrowInputError("point cloud has {} points but {} part labels", points->rows(), part->size());
  }
  if (!(size->array() > 0).all() || !size->allFinite()) {
    ThrowInputError("object size must be positive, got ({}, {}, {})", size->x(), size->y(),
                    size->z());
  }
  if (record.kind == DeformKind::kNone) return record;
  RequireArticulation(record, art);
  const Articulation no_art;
  const Articulation& a = art ? *art : no_art;
  DeformationRecord d = record;
  if (d.kind == DeformKind::kLidRotation) d.lid_angle = ClampLidAngle(d.lid_angle, a, options);
  const double scale = size->norm();
  const Vec3d extents = *size / scale;

  // Analytic bounds of the deformed object.
  Vec3d lo, hi;
  if (d.kind == DeformKind::kLidRotation) {
    lo = a.base_lo;
    hi = a.base_hi;
    for (const Vec3d& c : a.lid_corners) {
      const Vec3d r = RotateAboutHinge(c, a.hinge, d.lid_angle);
      lo = lo.cwiseMin(r);
      hi = hi.cwiseMax(r);
    }
  } else {
    Vec3d g = d.gamma;
    g[d.axis] = d.gamma_max;  // S(+-1/2) = gamma_max, and S(P*) P* is monotone
    hi = 0.5 * g.cwiseProduct(extents);
    lo = -hi;
  }
  d.center = 0.5 * (lo + hi);
  d.diag = (hi - lo).norm();

  for (Eigen::Index i = 0; i < points->rows(); ++i) {
    const Vec3d p = points->row(i).cast<double>().transpose() / scale;
    const bool has_nocs = nocs->rows() != 0;
    const Vec3d n =
        has_nocs ? Vec3d(nocs->row(i).cast<double>().transpose() - Vec3d::Constant(0.5)) : p;
    const bool lid = part ? (*part)[i] == kPartLid : IsLidByPosition(has_nocs ? n : p, a);
    points->row(i) =
        ((DeformPoint(d, extents, a, p, lid) - d.center) * scale).cast<float>().transpose();
    if (has_nocs) {
      nocs->row(i) =
          ((DeformPoint(d, extents, a, n, lid) - d.center) / d.diag + Vec3d::Constant(0.5))
              .cast<float>()
              .transpose();
    }
  }
  *size = (hi - lo) * scale;
  return d;
}

}  // namespace rbpsim::shapes
