#pragma once
// Image files of a rendered frame:
//  * OpenEXR (lossless ZIP, float32): depth as channel "Z" (metres, 0 = no
//    hit), NOCS maps as channels "R", "G", "B" (the OpenEXR conventions for
//    depth and colour), or any named channels.
//  * 16-bit single-channel PNG for instance, category and part ids.
// Files are written whole (WriteFileAtomic) or not at all; a bad or missing
// file throws InputError naming the path and what is wrong.

#include <string>
#include <vector>

#include "core/fs.h"
#include "core/image.h"

namespace rbpsim::dataset {

/// The largest image side the readers accept, that of the largest camera a suite
/// may declare (scenes/README.md): a PNG or EXR declaring more is refused from its
/// header, before the decoder allocates width x height pixels.
constexpr int kMaxImageSide = 8192;

/// Throws InputError naming `what` unless `bytes` start with a PNG signature and
/// an IHDR of 1..kMaxImageSide pixels per side.
void CheckPngHeader(const std::string& bytes, const std::string& what);

/// Writes a float image with one named channel per image channel (e.g.
/// {"R", "G", "B"}); names must be non-empty and distinct.
void WriteExr(const fs::path& path, const Image<float>& image,
              const std::vector<std::string>& channels);
/// Reads the named channels (in that order) of an EXR file as float32.
Image<float> ReadExr(const fs::path& path, const std::vector<std::string>& channels);

/// Depth z in metres as channel "Z".
void WriteDepthExr(const fs::path& path, const DepthImage& depth);
DepthImage ReadDepthExr(const fs::path& path);
/// NOCS map {H, W, 3} as channels "R", "G", "B".
void WriteNocsExr(const fs::path& path, const Image<float>& nocs);
Image<float> ReadNocsExr(const fs::path& path);

/// 16-bit single-channel PNG (ids: 0 = background). `level` is the zlib level 0-9.
void WriteLabelPng16(const fs::path& path, const LabelImage& labels, int level = 3);
LabelImage ReadLabelPng16(const fs::path& path);

}  // namespace rbpsim::dataset
