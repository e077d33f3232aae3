#pragma once
// What the ray-caster renders: objects (instances of meshes added to a
// Raycaster) and support geometry (table, background, occluders). Plain data,
// no Embree; the caller fills it per frame.
//
// Frames: every pose here is camera_from_<thing> in the OpenCV camera frame
// (x right, y down, z forward), metres.

#include <cstdint>
#include <vector>

#include "core/pose.h"
#include "core/types.h"

namespace rbpsim::renderer {

/// Handle of a mesh stored in a Raycaster (index in insertion order).
using MeshId = int;

/// One object: a mesh placed by a similarity transform. A mesh in the NOCS
/// frame (tight bbox centred at the origin, diagonal 1) placed with
/// scale = s renders at metric size s * extents, and its NOCS map value is
/// p_in_mesh + 0.5 (p_in_mesh = hit point in mesh units, before scaling).
struct ObjectInstance {
  MeshId mesh = -1;
  /// p_in_camera = camera_from_object * (scale * p_in_mesh).
  Pose camera_from_object;
  double scale = 1.0;        ///< uniform, > 0 (metres per mesh unit)
  uint16_t instance_id = 1;  ///< value in the instance map: unique in the scene, 1..65535
  uint16_t category_id = 1;  ///< value in the category map (caller's label; 0 = background)
};

/// Shape of a support primitive. Each is the unit primitive scaled by `size`
/// in its own frame, centred at the origin:
///  * kPlane: rectangle |x| <= sx/2, |z| <= sz/2 in the plane y = 0 (sy unused);
///  * kBox: |x| <= sx/2, |y| <= sy/2, |z| <= sz/2;
///  * kCylinder: axis y, |y| <= sy/2, elliptic section of diameters sx, sz.
enum class SupportKind { kPlane, kBox, kCylinder };

/// Support geometry: occludes and writes depth/normals, but is not an object
/// (instance and category maps stay 0, no NOCS, no ObjectStats).
struct SupportPrimitive {
  SupportKind kind = SupportKind::kPlane;
  Pose camera_from_primitive;
  Vec3d size = Vec3d::Ones();  ///< full extents in metres, see SupportKind

  static SupportPrimitive Plane(const Pose& camera_from_plane, double size_x, double size_z);
  static SupportPrimitive Box(const Pose& camera_from_box, const Vec3d& size);
  static SupportPrimitive Cylinder(const Pose& camera_from_cylinder, double radius, double height);
  /// A fronto-parallel rectangle at depth z (metres) that covers the whole view
  /// of a camera with the given field of view (tan of the half angles), with margin.
  static SupportPrimitive Background(double z, double tan_half_fov_x, double tan_half_fov_y);
};

/// A frame's content. Objects keep their order in Frame::objects.
struct RenderScene {
  std::vector<ObjectInstance> objects;
  std::vector<SupportPrimitive> supports;
};

}  // namespace rbpsim::renderer
