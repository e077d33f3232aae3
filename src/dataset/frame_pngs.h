#pragma once
// The PNGs of one observation that both dataset layouts write: the sensor
// depth and the detector masks. A frame written as BOP and NOCS encodes each
// once (deflating is most of what writing a frame costs).

#include <map>
#include <string>
#include <utility>

#include "scene/synthesis.h"

namespace rbpsim::dataset {

class FramePngs {
 public:
  /// `obs` must outlive this object.
  explicit FramePngs(const scene::Observation& obs) : obs_(obs) {}
  FramePngs(const FramePngs&) = delete;
  FramePngs& operator=(const FramePngs&) = delete;

  /// uint16 depth, z · 1000 / depth_scale_mm per pixel (DepthToU16).
  const std::string& Depth(double depth_scale_mm, int png_level);
  /// 0/255 detector mask of object `i` (obs.masks[i], which must be detected).
  const std::string& PredMask(size_t i, int png_level);

 private:
  const scene::Observation& obs_;
  std::map<std::pair<double, int>, std::string> depth_;
  std::map<std::pair<size_t, int>, std::string> pred_;
};

}  // namespace rbpsim::dataset
