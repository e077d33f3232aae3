#pragma once
// PNG encoding for the dataset writers, to memory so that
// files go through WriteFileAtomic. The zlib level trades size for speed
// (rbpsim render --png-level; 1 is ~4x faster than 6 on masks and depth).

#include <cstdint>
#include <string>

#include "core/image.h"

namespace rbpsim::dataset {

/// 8-bit, 1 or 3 channels (3 = R, G, B in the file, as written here).
std::string EncodePng8(const Image<uint8_t>& image, int level);
/// 16-bit, 1 channel.
std::string EncodePng16(const Image<uint16_t>& image, int level);

/// Decodes an 8-bit or 16-bit PNG as stored (channels in file order R, G, B).
/// Throws InputError naming `what` when it is not a readable PNG (CheckPngHeader first).
Image<uint8_t> DecodePng8(const std::string& bytes, const std::string& what);
Image<uint16_t> DecodePng16(const std::string& bytes, const std::string& what);

/// Metric depth to uint16 at `mm_per_unit` (BOP depth_scale): round(z·1000 / scale),
/// clipped to 65535 (bop_toolkit does not clip; we must).
Image<uint16_t> DepthToU16(const DepthImage& depth, double depth_scale_mm);
/// `image` must have 1 channel (the readers check decoded PNGs first).
DepthImage U16ToDepth(const Image<uint16_t>& image, double depth_scale_mm);

}  // namespace rbpsim::dataset
