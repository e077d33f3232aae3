#pragma once
// Small rendered previews of NOCS-frame shapes for coverage.html: the test
// shape beside its nearest training shape. Ray-cast with the renderer from a
// fixed three-quarter view (so two previews compare directly), coloured by
// NOCS coordinate and shaded by a fixed light, on white; PNG as a data: URI.

#include <string>

#include "core/image.h"
#include "core/mesh.h"

namespace rbpsim::coverage {

struct PreviewOptions {
  int size = 160;               ///< square image, pixels
  double elevation_deg = 25.0;  ///< view direction above the shape's x-z plane
  double azimuth_deg = 35.0;    ///< about its y axis, from +z towards +x
};

/// RGB {size, size, 3}. The mesh must be in the NOCS frame (bbox centred,
/// diagonal 1); it fills about 60 % of the width. InputError for an empty mesh.
Image<uint8_t> RenderPreview(const TriangleMesh& mesh_nocs, const PreviewOptions& options = {});

/// "data:image/png;base64,..." of an 8-bit RGB image.
std::string PngDataUri(const Image<uint8_t>& rgb);

/// RFC 4648 base64 with padding.
std::string Base64(const std::string& bytes);

}  // namespace rbpsim::coverage
