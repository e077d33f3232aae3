#pragma once
// Observation → network input (rbp_pose_reference.md §3, "Points"): pixels in
// the instance mask with valid depth are back-projected with the pinhole model
// (x = (u − cx)·z/fx, y = (v − cy)·z/fy, z) and N of them are sampled: without
// replacement when there are enough, else all of them plus draws with
// replacement. Too few valid pixels is a recorded failure, not an error.

#include <string>

#include "core/camera.h"
#include "core/image.h"
#include "core/object_sample.h"
#include "core/rng.h"

namespace rbpsim::pose {

struct PreprocessOptions {
  int num_points = 1028;  ///< N (NetConfig::num_points)
  int min_points = 32;    ///< fewer valid pixels than this → failure
  void Check() const;     ///< throws InputError on non-positive counts
};

struct PreprocessResult {
  bool ok = false;
  std::string failure;  ///< e.g. "too few points (12 < 32)"
  int valid_pixels = 0;
  ObjectSample sample;  ///< points {N,3} metres, camera frame; category set
};

/// `mask`: nonzero = object (same size as `depth`). Depth in metres, 0 or
/// non-finite = no measurement.
PreprocessResult Preprocess(const DepthImage& depth, const Camera& camera, const MaskImage& mask,
                            Category category, const PreprocessOptions& options, Rng& rng);
/// Same with an instance-id image: the mask is `labels == instance`.
PreprocessResult Preprocess(const DepthImage& depth, const Camera& camera, const LabelImage& labels,
                            int instance, Category category, const PreprocessOptions& options,
                            Rng& rng);

/// N rows of `points`: a random subset when there are at least N, else all
/// rows then draws with replacement. `points` must be non-empty.
Points3f SamplePoints(const Points3f& points, int n, Rng& rng);

}  // namespace rbpsim::pose
