#include "baselines/kd_tree.h"

#include <algorithm>
#include <limits>

#include "core/error.h"

namespace rbpsim::baselines {
namespace {
constexpr int kLeafSize = 8;
}  // namespace

KdTree::KdTree(const Points3f& points) {
  points_.reserve(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i) points_.push_back(points.row(i).transpose());
  order_.resize(points_.size());
  for (size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  if (!points_.empty()) Build(0, size(), 0);
}

int KdTree::Build(int begin, int end, int depth) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back({begin, end});
  if (end - begin <= kLeafSize) return index;
  // Split on the axis of largest extent, at the median.
  Vec3f lo = points_[order_[begin]], hi = lo;
  for (int i = begin; i < end; ++i) {
    lo = lo.cwiseMin(points_[order_[i]]);
    hi = hi.cwiseMax(points_[order_[i]]);
  }
  int axis;
  (hi - lo).maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int a, int b) { return points_[a][axis] < points_[b][axis]; });
  const float split = points_[order_[mid]][axis];
  const int left = Build(begin, mid, depth + 1);
  const int right = Build(mid, end, depth + 1);
  Node& node = nodes_[index];
  node.axis = axis;
  node.split = split;
  node.left = left;
  node.right = right;
  return index;
}

void KdTree::Search(int index, const Vec3f& q, int& best, float& best_d2) const {
  const Node& node = nodes_[index];
  if (node.axis < 0) {
    for (int i = node.begin; i < node.end; ++i) {
      const float d2 = (points_[order_[i]] - q).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = order_[i];
      }
    }
    return;
  }
  const float diff = q[node.axis] - node.split;
  const int near = diff < 0 ? node.left : node.right;
  const int far = diff < 0 ? node.right : node.left;
  Search(near, q, best, best_d2);
  if (diff * diff < best_d2) Search(far, q, best, best_d2);
}

int KdTree::Nearest(const Vec3f& q, float* squared_distance) const {
  RBPSIM_CHECK(!points_.empty());
  int best = -1;
  float best_d2 = std::numeric_limits<float>::infinity();
  Search(0, q, best, best_d2);
  if (squared_distance) *squared_distance = best_d2;
  return best;
}

}  // namespace rbpsim::baselines
