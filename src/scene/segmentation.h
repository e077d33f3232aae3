#pragma once
// Segmentation-error models: turn the renderer's exact instance masks into the
// masks a Mask R-CNN-like detector would hand RBP-Pose. Errors are expressed
// as a per-pixel signed boundary offset o(p) (px; > 0 grows, < 0 shrinks):
//   o(p) = level · (k + jitter · n(p)),  k ~ U[dilate_min, dilate_max] per detection,
// with n(p) a smooth unit-variance noise field (bilinear over a grid of
// spacing jitter_scale_px). A pixel outside the true mask joins when its
// distance to the mask is <= o(p) plus, by what lies there, level·bleed_background
// (label 0: table, background) or level·bleed_behind (another object farther
// than this one's median depth); nearer objects (occluders) get no bleed. A
// pixel inside leaves when its distance to the outside is <= -o(p). Distances
// are exact Euclidean (distance_transform.h), so "dilate by k" is the disc of
// radius k. A detection is missed with probability level·miss_prob, and
// always when it has fewer than min_visible_px visible pixels.
//
// Randomness: instance i of frame f draws from Rng::Derive(seed, {f, kMaskStream, i}).

#include <cstdint>
#include <vector>

#include "core/image.h"

namespace rbpsim::scene {

inline constexpr uint64_t kMaskStream = 0x3a5c'0001;

struct MaskErrorOptions {
  double miss_prob = 0.0;      ///< probability of a missed detection at level 1
  int min_visible_px = 0;      ///< smaller objects are never detected
  double dilate_min_px = 0.0;  ///< uniform offset range (negative erodes), px at level 1
  double dilate_max_px = 0.0;
  double jitter_px = 0.0;            ///< std of the boundary displacement field, px
  double jitter_scale_px = 8.0;      ///< its correlation length (grid spacing), px
  double bleed_background_px = 0.0;  ///< extra growth into background/table, px
  double bleed_behind_px = 0.0;      ///< extra growth into objects behind, px
  /// Throws InputError naming the bad field.
  void Check() const;
  /// True when every magnitude is zero: masks pass through unchanged.
  bool IsIdentity() const;
};

/// One detector output for one ground-truth instance.
struct DetectedMask {
  int instance = 0;       ///< id in the instance label image (1-based)
  bool detected = false;  ///< false: missed, `mask` empty
  MaskImage mask;         ///< {H,W} 0/1, full frame
  int pixel_count = 0;    ///< number of 1s in `mask`
};

class SegmentationModel {
 public:
  explicit SegmentationModel(const MaskErrorOptions& options = {});
  const MaskErrorOptions& options() const { return options_; }

  /// \param instances {H,W} uint16 instance ids, 0 = background (the exact render)
  /// \param depth {H,W} float32 z in metres of the exact render (decides "behind")
  /// \param ids the instance ids to detect, in output order
  /// \param level error level multiplier (>= 0; 0 passes masks through)
  std::vector<DetectedMask> Apply(const LabelImage& instances, const DepthImage& depth,
                                  const std::vector<int>& ids, double level, uint64_t seed,
                                  uint64_t frame) const;

 private:
  MaskErrorOptions options_;
};

}  // namespace rbpsim::scene
