#include "dataset/frame_pngs.h"

#include "core/error.h"
#include "dataset/bop_png.h"

namespace rbpsim::dataset {

const std::string& FramePngs::Depth(double depth_scale_mm, int png_level) {
  std::string& png = depth_[{depth_scale_mm, png_level}];
  if (png.empty()) png = EncodePng16(DepthToU16(obs_.depth, depth_scale_mm), png_level);
  return png;
}

const std::string& FramePngs::PredMask(size_t i, int png_level) {
  RBPSIM_CHECK_LT(i, obs_.masks.size());
  const scene::DetectedMask& det = obs_.masks[i];
  RBPSIM_CHECK(det.detected);
  std::string& png = pred_[{i, png_level}];
  if (png.empty()) {
    Image<uint8_t> pred(det.mask.width, det.mask.height, 1, 0);
    // Raw pointers: stores through a vector's uint8_t data may alias the
    // vector itself, and reloading its pointer per byte kept GCC from
    // vectorising the loop (1.4 % of a render job in perf).
    const uint8_t* in = det.mask.data.data();
    uint8_t* out = pred.data.data();
    for (size_t p = 0; p < pred.data.size(); ++p) out[p] = in[p] ? 255 : 0;
    png = EncodePng8(pred, png_level);
  }
  return png;
}

}  // namespace rbpsim::dataset
