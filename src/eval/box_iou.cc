#include "eval/box_iou.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace rbpsim::eval {
namespace {

// A convex polyhedron as a list of planar faces; each face is a polygon (vertex
// loop, any orientation) on the plane n.x = d with outward normal n.
struct Face {
  std::vector<Vec3d> vertices;
  Vec3d normal;
};
using Polyhedron = std::vector<Face>;

// Boxes are ~0.01-1 m; distances below this are "on the plane". Small compared
// with any box dimension, large compared with rounding of metre-scale values.
constexpr double kPlaneEpsilon = 1e-12;

Polyhedron BoxPolyhedron(const Box9D& box) {
  const Mat3d& R = box.camera_from_object.R;
  const Vec3d& t = box.camera_from_object.t;
  const Vec3d h = 0.5 * box.size;
  Polyhedron faces;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (double sign : {1.0, -1.0}) {
      Face face;
      face.normal = sign * R.col(axis);
      // Corners of the face in object coordinates, in loop order.
      for (const auto& [a, b] : std::array<std::pair<double, double>, 4>{
               {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}}}) {
        Vec3d p = Vec3d::Zero();
        p[axis] = sign * h[axis];
        p[u] = a * h[u];
        p[v] = b * h[v];
        face.vertices.push_back(R * p + t);
      }
      faces.push_back(std::move(face));
    }
  }
  return faces;
}

// Keeps the part of `poly` with n.x <= d. Faces are clipped by Sutherland-Hodgman;
// the new cap face collects every vertex that lies on the plane, ordered by angle
// about their centroid (the cap is convex).
Polyhedron Clip(const Polyhedron& poly, const Vec3d& n, double d) {
  Polyhedron out;
  std::vector<Vec3d> cap;
  bool clipped_any = false;
  for (const Face& face : poly) {
    Face kept;
    kept.normal = face.normal;
    const size_t count = face.vertices.size();
    for (size_t i = 0; i < count; ++i) {
      const Vec3d& a = face.vertices[i];
      const Vec3d& b = face.vertices[(i + 1) % count];
      const double da = n.dot(a) - d, db = n.dot(b) - d;
      const bool a_in = da <= kPlaneEpsilon, b_in = db <= kPlaneEpsilon;
      if (a_in != b_in) {
        const Vec3d x = a + (da / (da - db)) * (b - a);
        kept.vertices.push_back(x);
        cap.push_back(x);
      }
      if (b_in) {
        kept.vertices.push_back(b);
        if (db >= -kPlaneEpsilon) cap.push_back(b);
      } else {
        clipped_any = true;
      }
    }
    if (kept.vertices.size() >= 3) out.push_back(std::move(kept));
  }
  if (clipped_any && cap.size() >= 3 && !out.empty()) {
    Vec3d centre = Vec3d::Zero();
    for (const Vec3d& p : cap) centre += p;
    centre /= static_cast<double>(cap.size());
    // Any orthonormal basis of the plane.
    const Vec3d e1 = n.unitOrthogonal();
    const Vec3d e2 = n.cross(e1);
    std::sort(cap.begin(), cap.end(), [&](const Vec3d& p, const Vec3d& q) {
      return std::atan2(e2.dot(p - centre), e1.dot(p - centre)) <
             std::atan2(e2.dot(q - centre), e1.dot(q - centre));
    });
    out.push_back({std::move(cap), n});
  }
  return out;
}

// Volume of a convex polyhedron: sum of pyramids from an interior point to each face.
double Volume(const Polyhedron& poly) {
  Vec3d centre = Vec3d::Zero();
  int count = 0;
  for (const Face& face : poly)
    for (const Vec3d& p : face.vertices) centre += p, ++count;
  if (count == 0) return 0.0;
  centre /= count;
  double volume = 0.0;
  for (const Face& face : poly) {
    Vec3d area2 = Vec3d::Zero();  // twice the vector area
    const size_t m = face.vertices.size();
    for (size_t i = 0; i < m; ++i) area2 += face.vertices[i].cross(face.vertices[(i + 1) % m]);
    const double area = 0.5 * std::abs(area2.dot(face.normal));
    const double height = face.normal.dot(face.vertices[0] - centre);
    volume += area * std::max(height, 0.0) / 3.0;
  }
  return volume;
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
        corners.col(k++) = box.camera_from_object * Vec3d(0.5 * sx * box.size.x(),
                                                          0.5 * sy * box.size.y(),
                                                          0.5 * sz * box.size.z());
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
  Polyhedron poly = BoxPolyhedron(a);
  const Mat3d& R = b.camera_from_object.R;
  const Vec3d& t = b.camera_from_object.t;
  for (int axis = 0; axis < 3 && !poly.empty(); ++axis) {
    for (double sign : {1.0, -1.0}) {
      const Vec3d n = sign * R.col(axis);
      poly = Clip(poly, n, n.dot(t) + 0.5 * b.size[axis]);
      if (poly.empty()) break;
    }
  }
  return Volume(poly);
}

double TrueIouAsymmetric(const Box9D& pred, const Box9D& gt) {
  // Cheap rejection: bounding spheres apart.
  const double r = 0.5 * (pred.size.norm() + gt.size.norm());
  if ((pred.camera_from_object.t - gt.camera_from_object.t).squaredNorm() >= r * r) return 0.0;
  const double intersection = IntersectionVolume(pred, gt);
  const double uni = pred.size.prod() + gt.size.prod() - intersection;
  return std::clamp(intersection / uni, 0.0, 1.0);
}

double LegacyNocsIou(const Box9D& pred, const Box9D& gt, bool y_symmetric) {
  return BestOverYRotations(pred, gt, y_symmetric, LegacyNocsIouAsymmetric);
}

double TrueIou(const Box9D& pred, const Box9D& gt, bool y_symmetric) {
  return BestOverYRotations(pred, gt, y_symmetric, TrueIouAsymmetric);
}

}  // namespace rbpsim::eval
