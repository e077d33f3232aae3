#pragma once
// A small static 3-d tree for nearest-neighbour queries on a fixed point set
// (the ICP baseline's model points). Built once, queried many times.

#include <cstdint>
#include <vector>

#include "core/types.h"

namespace rbpsim::baselines {

class KdTree {
 public:
  /// Indexes the rows of `points` ({N,3}); the tree keeps its own copy.
  explicit KdTree(const Points3f& points);

  /// Index of the point nearest to `q` (ties: any); requires a non-empty tree.
  /// `squared_distance` (optional) receives its squared distance.
  int Nearest(const Vec3f& q, float* squared_distance = nullptr) const;

  int size() const { return static_cast<int>(points_.size()); }

 private:
  struct Node {
    int begin, end;  // range in order_ (leaf) or split position
    int left = -1, right = -1;
    int axis = -1;  // -1: leaf
    float split = 0.f;
  };
  int Build(int begin, int end, int depth);
  void Search(int node, const Vec3f& q, int& best, float& best_d2) const;

  std::vector<Vec3f> points_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

}  // namespace rbpsim::baselines
