#pragma once
// Surface samples of a shape in the NOCS frame, indexed for nearest-neighbour
// queries, and the symmetric Chamfer distance between two of them.
//
// [Reference] Achlioptas et al., "Learning Representations and Generative
// Models for 3D Point Clouds", ICML 2018 (Chamfer distance, MMD, COV).
//
// Chamfer here is the mean Euclidean (not squared) nearest-neighbour distance,
// averaged over both directions:
//   CD(A, B) = 1/2 [ mean_{a in A_q} d(a, B) + mean_{b in B_q} d(b, A) ],
// where A_q are the first `query_points` samples of A and d(a, B) is the
// distance to the nearest of ALL of B's samples (the dense set). Querying a
// sparse subset against a dense set keeps the sampling floor (CD of two
// samplings of one surface, ~0.5 / sqrt(dense density)) low at a modest cost.
// Two concentric spheres of radii 1 and r give |1 - r| plus that floor.

#include <memory>

#include "core/mesh.h"
#include "core/rng.h"
#include "core/types.h"

namespace rbpsim::coverage {

/// `count` points drawn uniformly (by area) on the triangles of `mesh`, in
/// the mesh's frame and units: {count,3}. The i-th point depends only on the
/// Rng state, so a prefix of the samples is itself a uniform sample.
/// Throws InputError for an empty mesh or one of zero area.
Points3f SampleSurface(const TriangleMesh& mesh, int count, Rng& rng);

/// A fixed point set with a k-d tree over it (nanoflann, PImpl).
class PointSet {
 public:
  /// \param points {N,3}, N >= 1 (copied).
  explicit PointSet(Points3f points);
  ~PointSet();
  PointSet(PointSet&&) noexcept;
  PointSet& operator=(PointSet&&) noexcept;

  /// Euclidean distance from `q` to the nearest point of the set.
  float NearestDistance(const Vec3f& q) const;
  /// Sum of NearestDistance over rows [begin, end) of `queries`.
  double SumNearest(const Points3f& queries, int begin, int end) const;

  const Points3f& points() const { return points_; }
  int size() const { return static_cast<int>(points_.rows()); }

 private:
  struct Impl;
  Points3f points_;
  std::unique_ptr<Impl> impl_;
};

/// CD(A, B) as defined above with the first `query_points` rows of each
/// (clamped to each set's size).
double Chamfer(const PointSet& a, const PointSet& b, int query_points);

}  // namespace rbpsim::coverage
