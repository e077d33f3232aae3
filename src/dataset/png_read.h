#pragma once
// Reading PNG files through libpng, for every reader of the dataset module
// (masks, depth, ids, NOCS maps). Its own file so that the binaries need
// libpng alone, not OpenCV's image codecs (which load ~110 shared libraries,
// GDAL's and GDCM's among them, at every start of rbpsim).

#include <cstdint>
#include <string>
#include <vector>

namespace rbpsim::dataset {

/// A PNG's pixels as stored: 1 channel (grey) or 3 (R, G, B in file order),
/// 8 or 16 bits per sample. Palettes become R, G, B; grey of 1, 2 or 4 bits
/// is widened to 8 (0..255); alpha channels and tRNS transparency are dropped.
struct PngPixels {
  int width = 0;
  int height = 0;
  int channels = 0;
  int bit_depth = 0;
  /// height rows of width * channels samples; 16-bit samples as uint16_t in host order.
  std::vector<uint8_t> samples;
};

/// Decodes `bytes` (CheckPngHeader first, so at most kMaxImageSide per side).
/// Throws InputError naming `what` when the file is not a readable PNG: a bad
/// chunk, CRC or zlib stream, or image data that ends early.
PngPixels ReadPngPixels(const std::string& bytes, const std::string& what);

}  // namespace rbpsim::dataset
