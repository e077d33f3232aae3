#include "eval/box_iou.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "core/error.h"

namespace rbpsim::eval {
namespace {

// A convex polyhedron as a list of planar faces; each face is a polygon (vertex
// loop, any orientation) on a plane with outward normal `normal`. Fixed capacity,
// no allocation: a box clipped by 6 planes has at most 12 faces, and each clip
// adds at most one vertex to a face (4 + 6 <= 10) and one cap of at most 12.
constexpr int kMaxFaces = 12;
constexpr int kMaxVertices = 16;
struct Face {
  std::array<Vec3d, kMaxVertices> vertices;
  int count = 0;
  Vec3d normal;
};
struct Polyhedron {
  std::array<Face, kMaxFaces> faces;
  int count = 0;
};

// Boxes are ~0.01-1 m; distances below this are "on the plane". Small compared
// with any box dimension, large compared with rounding of metre-scale values.
constexpr double kPlaneEpsilon = 1e-12;

void BoxPolyhedron(const Box9D& box, Polyhedron& poly) {
  const Mat3d& R = box.camera_from_object.R;
  const Vec3d& t = box.camera_from_object.t;
  const Vec3d h = 0.5 * box.size;
  static constexpr double kLoop[4][2] = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
  poly.count = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (double sign : {1.0, -1.0}) {
      Face& face = poly.faces[poly.count++];
      face.normal = sign * R.col(axis);
      face.count = 0;
      for (const auto& ab : kLoop) {
        Vec3d p;
        p[axis] = sign * h[axis];
        p[u] = ab[0] * h[u];
        p[v] = ab[1] * h[v];
        face.vertices[face.count++] = R * p + t;
      }
    }
  }
}

// A monotone function of atan2(y, x) without trigonometry, in (-2, 2].
double PseudoAngle(double x, double y) {
  const double sum = std::abs(x) + std::abs(y);
  if (sum == 0.0) return 0.0;
  const double p = 1.0 - x / sum;  // [0, 2]
  return y < 0 ? -p : p;
}

// Writes into `out` the part of `in` with n.x <= d. Faces are clipped by
// Sutherland-Hodgman; the new cap face collects every vertex that lies on the
// plane, ordered by angle about their centroid (the cap is convex).
void Clip(const Polyhedron& in, const Vec3d& n, double d, Polyhedron& out) {
  constexpr int kMaxCap = 2 * kMaxFaces * kMaxVertices;
  std::array<Vec3d, kMaxCap> cap;
  int cap_count = 0;
  bool clipped_any = false;
  out.count = 0;
  for (int f = 0; f < in.count; ++f) {
    const Face& face = in.faces[f];
    Face& kept = out.faces[out.count];
    kept.normal = face.normal;
    kept.count = 0;
    for (int i = 0; i < face.count; ++i) {
      const Vec3d& a = face.vertices[i];
      const Vec3d& b = face.vertices[(i + 1) % face.count];
      const double da = n.dot(a) - d, db = n.dot(b) - d;
      const bool a_in = da <= kPlaneEpsilon, b_in = db <= kPlaneEpsilon;
      if (a_in != b_in) {
        const Vec3d x = a + (da / (da - db)) * (b - a);
        kept.vertices[kept.count++] = x;
        cap[cap_count++] = x;
      }
      if (b_in) {
        kept.vertices[kept.count++] = b;
        if (db >= -kPlaneEpsilon) cap[cap_count++] = b;
      } else {
        clipped_any = true;
      }
    }
    if (kept.count >= 3) ++out.count;
  }
  if (!clipped_any || cap_count < 3 || out.count == 0) return;
  Vec3d centre = Vec3d::Zero();
  for (int i = 0; i < cap_count; ++i) centre += cap[i];
  centre /= cap_count;
  // Any orthonormal basis of the plane.
  const Vec3d e1 = n.unitOrthogonal();
  const Vec3d e2 = n.cross(e1);
  std::array<std::pair<double, int>, kMaxCap> order;
  for (int i = 0; i < cap_count; ++i) {
    const Vec3d q = cap[i] - centre;
    order[i] = {PseudoAngle(e1.dot(q), e2.dot(q)), i};
  }
  std::sort(order.begin(), order.begin() + cap_count);
  RBPSIM_CHECK_LT(out.count, kMaxFaces);
  Face& face = out.faces[out.count++];
  face.normal = n;
  face.count = 0;
  for (int i = 0; i < cap_count; ++i) {
    const Vec3d& p = cap[order[i].second];
    // Drop repeats (a vertex on the plane is shared by several faces).
    if (face.count > 0 && (p - face.vertices[face.count - 1]).squaredNorm() < 1e-24) continue;
    RBPSIM_CHECK_LT(face.count, kMaxVertices);
    face.vertices[face.count++] = p;
  }
}

// Volume of a convex polyhedron: sum of pyramids from an interior point to each face.
double Volume(const Polyhedron& poly) {
  Vec3d centre = Vec3d::Zero();
  int count = 0;
  for (int f = 0; f < poly.count; ++f)
    for (int i = 0; i < poly.faces[f].count; ++i) centre += poly.faces[f].vertices[i], ++count;
  if (count == 0) return 0.0;
  centre /= count;
  double volume = 0.0;
  for (int f = 0; f < poly.count; ++f) {
    const Face& face = poly.faces[f];
    Vec3d area2 = Vec3d::Zero();  // twice the vector area
    for (int i = 0; i < face.count; ++i)
      area2 += face.vertices[i].cross(face.vertices[(i + 1) % face.count]);
    const double area = 0.5 * std::abs(area2.dot(face.normal));
    const double height = face.normal.dot(face.vertices[0] - centre);
    volume += area * std::max(height, 0.0) / 3.0;
  }
  return volume;
}

// Separating-axis test for two oriented boxes (Gottschalk et al., "OBBTree",
// SIGGRAPH 1996): true when some axis separates them, so the IoU is 0.
bool Separated(const Box9D& a, const Box9D& b) {
  const Mat3d& Ra = a.camera_from_object.R;
  const Mat3d& Rb = b.camera_from_object.R;
  const Vec3d ha = 0.5 * a.size, hb = 0.5 * b.size;
  const Vec3d d = b.camera_from_object.t - a.camera_from_object.t;
  auto separates = [&](const Vec3d& axis) {
    const double len = axis.norm();
    if (len < 1e-9) return false;
    double ra = 0, rb = 0;
    for (int i = 0; i < 3; ++i) {
      ra += ha[i] * std::abs(Ra.col(i).dot(axis));
      rb += hb[i] * std::abs(Rb.col(i).dot(axis));
    }
    return std::abs(d.dot(axis)) > (ra + rb) * (1 + 1e-9);
  };
  for (int i = 0; i < 3; ++i)
    if (separates(Ra.col(i)) || separates(Rb.col(i))) return true;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (separates(Ra.col(i).cross(Rb.col(j)))) return true;
  return false;
}

Box9D RotatedAboutY(const Box9D& box, double angle) {
  Box9D rotated = box;
  rotated.camera_from_object.R = box.camera_from_object.R * RotationY(angle);
  return rotated;
}

template <typename F>
double BestOverYRotations(const Box9D& pred, const Box9D& gt, bool y_symmetric, F iou) {
  if (!y_symmetric) return iou(pred, gt);
  double best = 0.0;  // the official max_iou starts at 0
  for (int i = 0; i < kNumSymmetryRotations; ++i)
    best = std::max(best, iou(RotatedAboutY(pred, 2.0 * M_PI * i / kNumSymmetryRotations), gt));
  return best;
}

}  // namespace

Mat3d RotationY(double angle) {
  Mat3d r;
  r << std::cos(angle), 0, std::sin(angle), 0, 1, 0, -std::sin(angle), 0, std::cos(angle);
  return r;
}

Eigen::Matrix<double, 3, 8> NocsCorners(const Box9D& box) {
  Eigen::Matrix<double, 3, 8> corners;
  int k = 0;
  for (double sy : {1.0, -1.0})
    for (double sx : {1.0, -1.0})
      for (double sz : {1.0, -1.0})
        corners.col(k++) =
            box.camera_from_object *
            Vec3d(0.5 * sx * box.size.x(), 0.5 * sy * box.size.y(), 0.5 * sz * box.size.z());
  return corners;
}

double LegacyNocsIouAsymmetric(const Box9D& pred, const Box9D& gt) {
  // np.amax/amin(bbox_3d, axis=0) on [3, 8]: one value per corner (the quirk).
  const auto c1 = NocsCorners(pred);
  const auto c2 = NocsCorners(gt);
  const Eigen::Matrix<double, 1, 8> max1 = c1.colwise().maxCoeff(), min1 = c1.colwise().minCoeff();
  const Eigen::Matrix<double, 1, 8> max2 = c2.colwise().maxCoeff(), min2 = c2.colwise().minCoeff();
  const Eigen::Matrix<double, 1, 8> overlap = max1.cwiseMin(max2) - min1.cwiseMax(min2);
  const double intersection = overlap.minCoeff() < 0 ? 0.0 : overlap.prod();
  const double uni = (max1 - min1).prod() + (max2 - min2).prod() - intersection;
  return intersection / uni;
}

double IntersectionVolume(const Box9D& a, const Box9D& b) {
  if (Separated(a, b)) return 0.0;
  Polyhedron buffers[2];
  int current = 0;
  BoxPolyhedron(a, buffers[current]);
  const Mat3d& R = b.camera_from_object.R;
  const Vec3d& t = b.camera_from_object.t;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0}) {
      const Vec3d n = sign * R.col(axis);
      Clip(buffers[current], n, n.dot(t) + 0.5 * b.size[axis], buffers[1 - current]);
      current = 1 - current;
      if (buffers[current].count == 0) return 0.0;
    }
  }
  return Volume(buffers[current]);
}

double TrueIouAsymmetric(const Box9D& pred, const Box9D& gt) {
  const double intersection = IntersectionVolume(pred, gt);
  const double uni = pred.size.prod() + gt.size.prod() - intersection;
  return std::clamp(intersection / uni, 0.0, 1.0);
}

double LegacyNocsIou(const Box9D& pred, const Box9D& gt, bool y_symmetric) {
  return BestOverYRotations(pred, gt, y_symmetric, LegacyNocsIouAsymmetric);
}

double TrueIou(const Box9D& pred, const Box9D& gt, bool y_symmetric) {
  // Bounding spheres apart: 0 for every y rotation, skip the search.
  const double r = 0.5 * (pred.size.norm() + gt.size.norm());
  if ((pred.camera_from_object.t - gt.camera_from_object.t).squaredNorm() >= r * r) return 0.0;
  return BestOverYRotations(pred, gt, y_symmetric, TrueIouAsymmetric);
}

}  // namespace rbpsim::eval
