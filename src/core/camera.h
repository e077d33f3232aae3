#pragma once
// Pinhole camera in the OpenCV frame (x right, y down, z forward). Integer
// pixel coordinates are pixel centres: the ray of pixel (u, v) has direction
// ((u - cx)/fx, (v - cy)/fy, 1), so back-projection x = (u - cx) z / fx inverts
// a render exactly. Depth is z, not ray length.

#include <string>

#include "core/types.h"

namespace rbpsim {

struct Camera {
  double fx = 577.5;  ///< focal length, pixels
  double fy = 577.5;
  double cx = 319.5;  ///< principal point, pixels
  double cy = 239.5;
  int width = 640;  ///< image size, pixels
  int height = 480;

  /// REAL275: fx 591.0125, fy 590.16775, cx 322.525, cy 244.11084, 640x480.
  static Camera Real275();
  /// CAMERA25: fx = fy = 577.5, cx 319.5, cy 239.5, 640x480.
  static Camera Camera25();
  /// "real275" or "camera25" (case-insensitive); throws InputError otherwise.
  static Camera FromPreset(const std::string& name);

  Mat3d K() const;
  /// Camera-frame point (metres, z > 0) to pixel (u, v).
  Vec2d Project(const Vec3d& p_in_camera) const;
  /// Pixel (u, v) at depth z (metres) to the camera-frame point.
  Vec3d Backproject(double u, double v, double z) const;
  /// Throws InputError unless focal lengths are positive and finite and the size is positive.
  void Check() const;
  std::string ToString() const;
};

}  // namespace rbpsim
