#include "scene/segmentation.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "scene/distance_transform.h"
#include "scene/fast_normal.h"

namespace rbpsim::scene {
namespace {

struct Box {
  int u0, v0, u1, v1;  // inclusive
};

// Smooth unit-variance noise: N(0,1) at the nodes of a grid of spacing
// `scale` anchored at the image origin, bilinearly interpolated (the variance
// dips between nodes; the field's job is a plausible wobble, not exact
// statistics). Node (a, b) draws from CounterRng(key, its index in the
// image's grid), so the wobble at a pixel does not depend on the box it is
// evaluated over: a box one pixel larger (another silhouette) leaves the
// rest of the mask's wobble as it was (issue 19). Only the nodes around
// `crop` are drawn.
class NoiseField {
 public:
  NoiseField(uint64_t key, int image_width, double scale, const Box& crop)
      : u0_(crop.u0), v0_(crop.v0) {
    const int64_t stride = static_cast<int64_t>(image_width / scale) + 2;
    a0_ = static_cast<int>(crop.u0 / scale);
    b0_ = static_cast<int>(crop.v0 / scale);
    nu_ = static_cast<int>(crop.u1 / scale) + 2 - a0_;
    nv_ = static_cast<int>(crop.v1 / scale) + 2 - b0_;
    values_.resize(static_cast<size_t>(nu_) * nv_);
    for (int b = 0; b < nv_; ++b) {
      for (int a = 0; a < nu_; ++a) {
        CounterRng node(key, static_cast<uint64_t>((b0_ + b) * stride + a0_ + a));
        values_[static_cast<size_t>(b) * nu_ + a] = FastNormal(node);
      }
    }
    // Each column's and row's node and fraction, once (not two divisions per pixel).
    for (int u = crop.u0; u <= crop.u1; ++u) cols_.push_back(Split(u / scale));
    for (int v = crop.v0; v <= crop.v1; ++v) rows_.push_back(Split(v / scale));
  }
  /// The field at image pixel (u, v), inside the crop it was built for.
  double At(int u, int v) const {
    const auto [iu, fu] = cols_[u - u0_];
    const auto [iv, fv] = rows_[v - v0_];
    auto node = [&](int a, int b) {
      return values_[static_cast<size_t>(b - b0_) * nu_ + (a - a0_)];
    };
    return (1 - fv) * ((1 - fu) * node(iu, iv) + fu * node(iu + 1, iv)) +
           fv * ((1 - fu) * node(iu, iv + 1) + fu * node(iu + 1, iv + 1));
  }

 private:
  // A grid coordinate as its node and the fraction past it.
  static std::pair<int, double> Split(double g) {
    const int i = static_cast<int>(g);
    return {i, g - i};
  }
  int u0_, v0_;
  int a0_, b0_, nu_, nv_;
  std::vector<double> values_;
  std::vector<std::pair<int, double>> cols_, rows_;
};

}  // namespace

void MaskErrorOptions::Check() const {
  if (!(miss_prob >= 0 && miss_prob <= 1))
    ThrowInputError("segmentation: miss_prob must lie in [0, 1] (got {})", miss_prob);
  if (min_visible_px < 0)
    ThrowInputError("segmentation: min_visible_px must be >= 0 (got {})", min_visible_px);
  if (!(dilate_min_px <= dilate_max_px && std::fabs(dilate_min_px) <= 100 &&
        std::fabs(dilate_max_px) <= 100))
    ThrowInputError(
        "segmentation: dilate range must satisfy min <= max within ±100 px (got [{}, {}])",
        dilate_min_px, dilate_max_px);
  if (!(jitter_px >= 0 && jitter_px <= 50))
    ThrowInputError("segmentation: jitter must lie in [0, 50] px (got {})", jitter_px);
  if (!(jitter_scale_px >= 1 && jitter_scale_px <= 1000))
    ThrowInputError("segmentation: jitter_scale must lie in [1, 1000] px (got {})",
                    jitter_scale_px);
  if (!(bleed_background_px >= 0 && bleed_background_px <= 100))
    ThrowInputError("segmentation: bleed_background must lie in [0, 100] px (got {})",
                    bleed_background_px);
  if (!(bleed_behind_px >= 0 && bleed_behind_px <= 100))
    ThrowInputError("segmentation: bleed_behind must lie in [0, 100] px (got {})", bleed_behind_px);
}

bool MaskErrorOptions::IsIdentity() const {
  return miss_prob == 0 && min_visible_px == 0 && dilate_min_px == 0 && dilate_max_px == 0 &&
         jitter_px == 0 && bleed_background_px == 0 && bleed_behind_px == 0;
}

SegmentationModel::SegmentationModel(const MaskErrorOptions& options) : options_(options) {
  options_.Check();
}

std::vector<DetectedMask> SegmentationModel::Apply(const LabelImage& instances,
                                                   const DepthImage& depth,
                                                   const std::vector<int>& ids, double level,
                                                   uint64_t seed, uint64_t frame) const {
  RBPSIM_CHECK_EQ(instances.width, depth.width);
  RBPSIM_CHECK_EQ(instances.height, depth.height);
  RBPSIM_CHECK_GE(level, 0.0);
  const int w = instances.width, h = instances.height;
  const MaskErrorOptions& o = options_;
  std::vector<DetectedMask> out;
  out.reserve(ids.size());
  // Every object's exact-mask box and depths (row-major order) in one pass
  // over the image, not one pass per object.
  int max_id = 0;
  for (int id : ids) max_id = std::max(max_id, std::min(id, 65535));
  std::vector<Box> boxes(static_cast<size_t>(max_id) + 1, Box{w, h, -1, -1});
  std::vector<std::vector<float>> object_depths(boxes.size());
  for (int v = 0; v < h; ++v) {
    const uint16_t* labels = &instances.at(0, v);
    for (int u = 0; u < w; ++u) {
      const int id = labels[u];
      if (id == 0 || id > max_id) continue;
      Box& box = boxes[id];
      box = {std::min(box.u0, u), std::min(box.v0, v), std::max(box.u1, u), std::max(box.v1, v)};
      object_depths[id].push_back(depth.at(u, v));
    }
  }
  for (int id : ids) {
    DetectedMask det;
    det.instance = id;
    Rng rng = Rng::Derive(seed, {frame, kMaskStream, static_cast<uint64_t>(id)});
    // Exact mask, its box and median depth.
    Box box{w, h, -1, -1};
    std::vector<float> depths;
    if (id > 0 && id <= 65535) {
      box = boxes[id];
      depths = object_depths[id];  // a copy: ids may repeat
    } else {                       // not an instance id (0 = background): scan for it
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          if (instances.at(u, v) != id) continue;
          box = {std::min(box.u0, u), std::min(box.v0, v), std::max(box.u1, u),
                 std::max(box.v1, v)};
          depths.push_back(depth.at(u, v));
        }
      }
    }
    const int visible = static_cast<int>(depths.size());
    // Draw the miss first so the stream position does not depend on the mask.
    const bool missed = rng.Bernoulli(std::min(1.0, level * o.miss_prob));
    if (visible == 0 || visible < o.min_visible_px || missed) {
      out.push_back(std::move(det));
      continue;
    }
    det.detected = true;
    det.mask = MaskImage(w, h, 1, 0);
    const double k = level * rng.Uniform(o.dilate_min_px, o.dilate_max_px);
    const double jitter = level * o.jitter_px;
    if (level == 0 || o.IsIdentity() ||
        (k == 0 && jitter == 0 && o.bleed_background_px == 0 && o.bleed_behind_px == 0)) {
      const uint16_t* in = instances.data.data();
      uint8_t* mask = det.mask.data.data();  // a raw pointer: uint8_t stores may alias the vector
      for (size_t i = 0; i < instances.data.size(); ++i) mask[i] = in[i] == id;
      det.pixel_count = visible;
      out.push_back(std::move(det));
      continue;
    }
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
    const float median_depth = depths[depths.size() / 2];
    const double grow =
        std::max(0.0, k) + 3 * jitter + level * std::max(o.bleed_background_px, o.bleed_behind_px);
    const int pad = static_cast<int>(std::ceil(grow)) + 2;
    const Box crop{std::max(0, box.u0 - pad), std::max(0, box.v0 - pad),
                   std::min(w - 1, box.u1 + pad), std::min(h - 1, box.v1 + pad)};
    const int cw = crop.u1 - crop.u0 + 1, ch = crop.v1 - crop.v0 + 1;
    std::vector<uint8_t> inside(static_cast<size_t>(cw) * ch), outside(inside.size());
    for (int v = 0; v < ch; ++v) {
      for (int u = 0; u < cw; ++u) {
        const bool in = instances.at(crop.u0 + u, crop.v0 + v) == id;
        inside[static_cast<size_t>(v) * cw + u] = in;
        outside[static_cast<size_t>(v) * cw + u] = !in;
      }
    }
    const std::vector<float> d2_out = SquaredDistanceTransform(inside, cw, ch);
    const std::vector<float> d2_in = SquaredDistanceTransform(outside, cw, ch);
    const NoiseField noise(rng.NextU64(), w, o.jitter_scale_px, crop);
    for (int v = 0; v < ch; ++v) {
      for (int u = 0; u < cw; ++u) {
        const size_t i = static_cast<size_t>(v) * cw + u;
        const int gu = crop.u0 + u, gv = crop.v0 + v;
        const double offset = k + (jitter > 0 ? jitter * noise.At(gu, gv) : 0.0);
        bool keep;
        if (inside[i]) {
          keep = offset >= 0 || d2_in[i] > offset * offset;
        } else {
          const int label = instances.at(gu, gv);
          double bleed = 0;
          if (label == 0) {
            bleed = level * o.bleed_background_px;
          } else if (depth.at(gu, gv) > median_depth) {
            bleed = level * o.bleed_behind_px;
          }
          const double reach = offset + bleed;
          keep = reach > 0 && d2_out[i] <= reach * reach;
        }
        if (keep) {
          det.mask.at(gu, gv) = 1;
          ++det.pixel_count;
        }
      }
    }
    if (det.pixel_count == 0) det.detected = false;  // eroded away: the detector saw nothing
    out.push_back(std::move(det));
  }
  return out;
}

}  // namespace rbpsim::scene
