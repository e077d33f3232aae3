#include "coverage/point_set.h"

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>
#include <vector>

#include "core/error.h"

namespace rbpsim::coverage {

Points3f SampleSurface(const TriangleMesh& mesh, int count, Rng& rng) {
  RBPSIM_CHECK_GE(count, 1);
  if (mesh.faces.empty()) ThrowInputError("cannot sample the surface of an empty mesh");
  // Cumulative triangle areas; a uniform draw picks a triangle by area.
  std::vector<double> cumulative(mesh.faces.size());
  double total = 0.0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Vec3i& t = mesh.faces[f];
    const Vec3d a = mesh.vertices[t[0]].cast<double>();
    const Vec3d b = mesh.vertices[t[1]].cast<double>();
    const Vec3d c = mesh.vertices[t[2]].cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[f] = total;
  }
  if (!(total > 0.0)) ThrowInputError("cannot sample the surface of a mesh of zero area");
  Points3f out(count, 3);
  for (int i = 0; i < count; ++i) {
    const double pick = rng.Uniform() * total;
    const size_t f = std::min<size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
        cumulative.size() - 1);
    // Uniform on the triangle: p = (1 - sqrt(u)) a + sqrt(u) (1 - v) b + sqrt(u) v c.
    const double su = std::sqrt(rng.Uniform());
    const double v = rng.Uniform();
    const Vec3i& t = mesh.faces[f];
    const Vec3d p = (1.0 - su) * mesh.vertices[t[0]].cast<double>() +
                    su * (1.0 - v) * mesh.vertices[t[1]].cast<double>() +
                    su * v * mesh.vertices[t[2]].cast<double>();
    out.row(i) = p.cast<float>().transpose();
  }
  return out;
}

namespace {

// nanoflann's dataset adaptor over the rows of a Points3f.
struct Cloud {
  const Points3f* points;
  size_t kdtree_get_point_count() const { return static_cast<size_t>(points->rows()); }
  float kdtree_get_pt(size_t i, size_t dim) const {
    return (*points)(static_cast<Eigen::Index>(i), dim);
  }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud,
                                                 3, uint32_t>;

// Leaf size of the tree: nanoflann's default.
constexpr size_t kLeafSize = 10;

}  // namespace

struct PointSet::Impl {
  Cloud cloud;
  Tree tree;
  explicit Impl(const Points3f* points)
      : cloud{points}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize)) {}
};

PointSet::PointSet(Points3f points) : points_(std::move(points)) {
  RBPSIM_CHECK_GE(points_.rows(), 1);
  impl_ = std::make_unique<Impl>(&points_);
}

PointSet::~PointSet() = default;

// Moving a PointSet moves the Points3f buffer (its address stays the same
// Eigen heap block), so the tree's pointer into it must be re-aimed.
PointSet::PointSet(PointSet&& other) noexcept
    : points_(std::move(other.points_)), impl_(std::move(other.impl_)) {
  if (impl_) impl_->cloud.points = &points_;
}

PointSet& PointSet::operator=(PointSet&& other) noexcept {
  points_ = std::move(other.points_);
  impl_ = std::move(other.impl_);
  if (impl_) impl_->cloud.points = &points_;
  return *this;
}

float PointSet::NearestDistance(const Vec3f& q) const {
  uint32_t index = 0;
  float d2 = 0.f;
  nanoflann::KNNResultSet<float, uint32_t> result(1);
  result.init(&index, &d2);
  impl_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
  return std::sqrt(d2);
}

double PointSet::SumNearest(const Points3f& queries, int begin, int end) const {
  double sum = 0.0;
  for (int i = begin; i < end; ++i) {
    const Vec3f q = queries.row(i).transpose();
    sum += NearestDistance(q);
  }
  return sum;
}

double Chamfer(const PointSet& a, const PointSet& b, int query_points) {
  RBPSIM_CHECK_GE(query_points, 1);
  const int na = std::min(query_points, a.size());
  const int nb = std::min(query_points, b.size());
  return 0.5 * (b.SumNearest(a.points(), 0, na) / na + a.SumNearest(b.points(), 0, nb) / nb);
}

}  // namespace rbpsim::coverage
