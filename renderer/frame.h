#pragma once
// What the ray-caster returns for one frame, and which outputs to compute.

#include <cstdint>
#include <vector>

#include "core/image.h"

namespace rbpsim::renderer {

/// Which outputs Render computes. Depth is always computed.
struct RenderOptions {
  bool labels = true;        ///< instance and category maps (and part map when meshes have parts)
  bool nocs = true;          ///< NOCS map
  bool normals = true;       ///< camera-frame normals and incidence angle
  bool object_stats = true;  ///< ObjectStats (needs labels; forces them on internally)
  bool amodal_masks = true;  ///< keep each object's amodal mask in its ObjectStats
  /// The amodal render of an object alone is clipped to the image enlarged by
  /// this many image sizes on every side (BOP renders at 3x: margin 1).
  double amodal_margin = 1.0;
  int tile_size = 16;  ///< pixels per tile side, multiple of 4 (one tile = one TBB task)

  /// Depth only: the cheapest frame.
  static RenderOptions DepthOnly();
  /// Throws InputError on a bad tile size or margin.
  void Check() const;
};

/// Pixel rectangle [x, x+w) x [y, y+h) in image coordinates (BOP's
/// [x, y, w, h]); may extend outside the image for amodal boxes.
/// Empty is {-1, -1, -1, -1}, as BOP writes an invisible object's box.
struct PixelBox {
  int x = -1;
  int y = -1;
  int w = -1;
  int h = -1;
  bool empty() const { return w <= 0 || h <= 0; }
};

/// Per-object ground truth, in the order of RenderScene::objects.
struct ObjectStats {
  uint16_t instance_id = 0;
  /// Pixels of the object rendered alone, over the unclipped (enlarged) image:
  /// the part outside the image counts too, as BOP's px_count_all does.
  int64_t px_count_all = 0;
  /// Pixels of the instance map equal to this object (inside the image).
  int64_t px_count_visib = 0;
  double visib_fract = 0.0;  ///< px_count_visib / px_count_all, 0 when px_count_all is 0
  PixelBox bbox_obj;         ///< bbox of the amodal mask (may extend outside the image)
  PixelBox bbox_visib;       ///< bbox of the visible pixels (inside the image)
  /// Amodal mask (0/1) over amodal_box, i.e. mask(i, j) is pixel
  /// (amodal_box.x + i, amodal_box.y + j). Empty unless RenderOptions::amodal_masks.
  MaskImage amodal_mask;
  PixelBox amodal_box;  ///< the rectangle that was ray-cast (projected mesh bbox, clipped)
  /// Per part label p (Raycaster::AddMesh face_parts): pixels of faces with
  /// label p, amodal and visible. Empty when the mesh has no part labels.
  std::vector<int64_t> part_px_all;
  std::vector<int64_t> part_px_visib;
};

/// One rendered frame. Images are {H, W} (or {H, W, 3}), row-major, pixel
/// (u, v) = (column, row); outputs that were not requested are empty.
struct Frame {
  DepthImage depth;         ///< float32 z in metres (not ray length), 0 = no hit
  LabelImage instance_ids;  ///< uint16 ObjectInstance::instance_id, 0 = no object
  LabelImage category_ids;  ///< uint16 ObjectInstance::category_id, 0 = no object
  LabelImage part_ids;      ///< uint16 face part label + 1, 0 = none (only when a mesh has parts)
  Image<float> nocs;        ///< float32 x3, NOCS coordinate (p_in_mesh + 0.5), 0 off objects
  Image<float> normals;     ///< float32 x3, unit face normal in the camera frame, facing the camera
  Image<float>
      incidence;  ///< float32 radians in [0, pi/2]: angle between normal and -ray, 0 = no hit
  std::vector<ObjectStats> objects;
};

}  // namespace rbpsim::renderer
