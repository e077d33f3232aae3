#pragma once
// Preview PNGs for looking at a frame: depth through a colormap, instance ids
// as colours over the depth. 8-bit RGB images {H, W, 3}, channels R, G, B.

#include "core/fs.h"
#include "core/image.h"

namespace rbpsim::dataset {

struct DepthPreviewOptions {
  /// Depth range mapped to the colormap (metres). Both 0 = the valid pixels' min and max.
  float z_min = 0.0f;
  float z_max = 0.0f;
  void Check() const;  ///< throws InputError unless 0 <= z_min <= z_max (or both 0)
};

/// Depth through the Turbo colormap, near = blue end, far = red end; pixels
/// with depth 0 (no hit) are black.
Image<uint8_t> DepthPreview(const DepthImage& depth, const DepthPreviewOptions& options = {});

/// Depth as grey shading (near = bright) with each instance id blended in its
/// own colour (a fixed hue per id, the same in every frame) and a 1-pixel
/// darker outline where the id changes; background (id 0) stays grey.
Image<uint8_t> InstancePreview(const DepthImage& depth, const LabelImage& ids);

/// The colour of an instance id in InstancePreview (R, G, B).
void IdColour(uint16_t id, uint8_t rgb[3]);

/// Writes an 8-bit RGB (or 1-channel grey) image as PNG, atomically.
void WritePreviewPng(const fs::path& path, const Image<uint8_t>& rgb);

}  // namespace rbpsim::dataset
