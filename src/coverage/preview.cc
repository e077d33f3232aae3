#include "coverage/preview.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "dataset/bop_png.h"
#include "renderer/raycaster.h"
#include "scene/sampler.h"

namespace rbpsim::coverage {

Image<uint8_t> RenderPreview(const TriangleMesh& mesh_nocs, const PreviewOptions& options) {
  if (options.size < 8 || options.size > 2048)
    ThrowInputError("preview size must be in [8, 2048] (got {})", options.size);
  renderer::Raycaster raycaster;
  const renderer::MeshId mesh = raycaster.AddMesh(mesh_nocs);
  // A camera 1.6 NOCS units away with a field of view of 2 atan(0.5): the
  // shape's bounding sphere (radius 0.5) spans 0.5 / (1.6 * 0.5) = 62 % of the width.
  constexpr double kDistance = 1.6;
  Camera camera;
  camera.width = camera.height = options.size;
  camera.fx = camera.fy = options.size;
  camera.cx = camera.cy = 0.5 * options.size - 0.5;
  const double e = options.elevation_deg * M_PI / 180, a = options.azimuth_deg * M_PI / 180;
  const Vec3d eye =
      kDistance * Vec3d(std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a));
  renderer::RenderScene scene;
  scene.objects.push_back({mesh, scene::LookAt(eye, Vec3d::Zero(), 0.0).Inverse(), 1.0, 1, 1});
  const renderer::Frame frame = raycaster.Render(scene, camera);
  // Light from the upper left, in front (camera frame: x right, y down, z forward).
  const Vec3d light = Vec3d(-0.35, -0.55, -1.0).normalized();
  Image<uint8_t> rgb(options.size, options.size, 3, 255);
  for (int v = 0; v < options.size; ++v) {
    for (int u = 0; u < options.size; ++u) {
      if (frame.instance_ids.at(u, v) == 0) continue;
      const Vec3d n(frame.normals.at(u, v, 0), frame.normals.at(u, v, 1),
                    frame.normals.at(u, v, 2));
      const double shade = 0.35 + 0.65 * std::max(0.0, n.dot(light));
      for (int c = 0; c < 3; ++c) {
        const double nocs = std::clamp(static_cast<double>(frame.nocs.at(u, v, c)), 0.0, 1.0);
        // Lift the NOCS colour off black so dark corners still show their shading.
        const double base = 0.2 + 0.8 * nocs;
        rgb.at(u, v, c) =
            static_cast<uint8_t>(std::lround(255 * std::clamp(base * shade, 0.0, 1.0)));
      }
    }
  }
  return rgb;
}

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t b0 = static_cast<uint8_t>(bytes[i]);
    const uint32_t b1 = i + 1 < bytes.size() ? static_cast<uint8_t>(bytes[i + 1]) : 0;
    const uint32_t b2 = i + 2 < bytes.size() ? static_cast<uint8_t>(bytes[i + 2]) : 0;
    const uint32_t w = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(w >> 18) & 63];
    out += kAlphabet[(w >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(w >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[w & 63] : '=';
  }
  return out;
}

std::string PngDataUri(const Image<uint8_t>& rgb) {
  return "data:image/png;base64," + Base64(dataset::EncodePng8(rgb, 9));
}

}  // namespace rbpsim::coverage
