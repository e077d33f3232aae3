#include "core/camera.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "core/error.h"

namespace rbpsim {

Camera Camera::Real275() { return {591.0125, 590.16775, 322.525, 244.11084, 640, 480}; }
Camera Camera::Camera25() { return {577.5, 577.5, 319.5, 239.5, 640, 480}; }

Camera Camera::FromPreset(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (lower == "real275") return Real275();
  if (lower == "camera25") return Camera25();
  ThrowInputError("unknown camera preset \"{}\" (expected real275 or camera25)", name);
}

Mat3d Camera::K() const {
  Mat3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Vec2d Camera::Project(const Vec3d& p) const {
  return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
}

Vec3d Camera::Backproject(double u, double v, double z) const {
  return {(u - cx) * z / fx, (v - cy) * z / fy, z};
}

void Camera::Check() const {
  if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0)) {
    ThrowInputError("camera: focal lengths must be positive and finite (fx={}, fy={})", fx, fy);
  }
  if (!(std::isfinite(cx) && std::isfinite(cy))) {
    ThrowInputError("camera: principal point must be finite (cx={}, cy={})", cx, cy);
  }
  if (width <= 0 || height <= 0) {
    ThrowInputError("camera: image size must be positive ({}x{})", width, height);
  }
}

std::string Camera::ToString() const {
  return fmt::format("Camera(fx={}, fy={}, cx={}, cy={}, {}x{})", fx, fy, cx, cy, width, height);
}

}  // namespace rbpsim
