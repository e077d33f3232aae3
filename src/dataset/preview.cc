#include "dataset/preview.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "dataset/bop_png.h"

namespace rbpsim::dataset {
namespace {

void CheckSameSize(const DepthImage& depth, const LabelImage& ids) {
  if (depth.width != ids.width || depth.height != ids.height || depth.channels != 1 ||
      ids.channels != 1) {
    ThrowInputError("preview: depth {}x{}x{} and ids {}x{}x{} must be same-size single-channel",
                    depth.width, depth.height, depth.channels, ids.width, ids.height, ids.channels);
  }
}

// Valid-depth range, or (0, 0) when no pixel is valid.
void DepthRange(const DepthImage& depth, float* lo, float* hi) {
  *lo = std::numeric_limits<float>::max();
  *hi = 0.0f;
  for (float z : depth.data) {
    if (z > 0.0f && std::isfinite(z)) {
      *lo = std::min(*lo, z);
      *hi = std::max(*hi, z);
    }
  }
  if (*hi == 0.0f) *lo = 0.0f;
}

}  // namespace

void DepthPreviewOptions::Check() const {
  if (!(z_min >= 0.0f && z_max >= z_min)) {
    ThrowInputError("depth preview: need 0 <= z_min <= z_max (got {}, {})", z_min, z_max);
  }
}

Image<uint8_t> DepthPreview(const DepthImage& depth, const DepthPreviewOptions& options) {
  options.Check();
  if (depth.channels != 1) ThrowInputError("depth preview: depth must have 1 channel");
  float lo = options.z_min, hi = options.z_max;
  if (lo == 0.0f && hi == 0.0f) DepthRange(depth, &lo, &hi);
  const float scale = hi > lo ? 255.0f / (hi - lo) : 0.0f;
  cv::Mat index(depth.height, depth.width, CV_8UC1);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      const float t = std::clamp((z - lo) * scale, 0.0f, 255.0f);
      index.at<uint8_t>(v, u) = static_cast<uint8_t>(std::lround(t));
    }
  }
  cv::Mat bgr;
  cv::applyColorMap(index, bgr, cv::COLORMAP_TURBO);
  Image<uint8_t> out(depth.width, depth.height, 3, 0);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      if (!(depth.at(u, v) > 0.0f)) continue;  // no hit: black
      const cv::Vec3b c = bgr.at<cv::Vec3b>(v, u);
      for (int k = 0; k < 3; ++k) out.at(u, v, k) = c[2 - k];
    }
  }
  return out;
}

void IdColour(uint16_t id, uint8_t rgb[3]) {
  // Golden-ratio hue steps keep neighbouring ids far apart on the wheel.
  const double hue = std::fmod(id * 0.618033988749895, 1.0) * 6.0;
  const int sector = static_cast<int>(hue);
  const double f = hue - sector;
  const double s = 0.85, val = 1.0;
  const double p = val * (1 - s), q = val * (1 - s * f), t = val * (1 - s * (1 - f));
  double r, g, b;
  switch (sector % 6) {
    case 0:
      r = val;
      g = t;
      b = p;
      break;
    case 1:
      r = q;
      g = val;
      b = p;
      break;
    case 2:
      r = p;
      g = val;
      b = t;
      break;
    case 3:
      r = p;
      g = q;
      b = val;
      break;
    case 4:
      r = t;
      g = p;
      b = val;
      break;
    default:
      r = val;
      g = p;
      b = q;
      break;
  }
  rgb[0] = static_cast<uint8_t>(std::lround(255 * r));
  rgb[1] = static_cast<uint8_t>(std::lround(255 * g));
  rgb[2] = static_cast<uint8_t>(std::lround(255 * b));
}

Image<uint8_t> InstancePreview(const DepthImage& depth, const LabelImage& ids) {
  CheckSameSize(depth, ids);
  float lo, hi;
  DepthRange(depth, &lo, &hi);
  Image<uint8_t> out(depth.width, depth.height, 3, 0);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      // Near = bright grey, far = dark grey, no hit = black.
      const float grey =
          z > 0.0f ? (hi > lo ? 230.0f - 170.0f * (z - lo) / (hi - lo) : 200.0f) : 0.0f;
      const uint16_t id = ids.at(u, v);
      if (id == 0) {
        for (int k = 0; k < 3; ++k) out.at(u, v, k) = static_cast<uint8_t>(std::lround(grey));
        continue;
      }
      const bool edge =
          (u > 0 && ids.at(u - 1, v) != id) || (u + 1 < ids.width && ids.at(u + 1, v) != id) ||
          (v > 0 && ids.at(u, v - 1) != id) || (v + 1 < ids.height && ids.at(u, v + 1) != id);
      uint8_t c[3];
      IdColour(id, c);
      for (int k = 0; k < 3; ++k) {
        const float blend = 0.6f * c[k] + 0.4f * grey;
        out.at(u, v, k) = static_cast<uint8_t>(std::lround(edge ? 0.5f * blend : blend));
      }
    }
  }
  return out;
}

void WritePreviewPng(const fs::path& path, const Image<uint8_t>& rgb) {
  if (rgb.empty() || (rgb.channels != 1 && rgb.channels != 3)) {
    ThrowInputError("{}: preview must be a non-empty 1- or 3-channel image", path.string());
  }
  WriteFileAtomic(path, EncodePng8(rgb, 6));
}

}  // namespace rbpsim::dataset
