#pragma once
// Scene sampling: from a suite cell and a frame index to a placed tabletop
// scene (shapes generated and deformed, upright on the table without
// interpenetration, camera on a sphere cap). Rendering and occluder search
// happen in synthesis.h; this part is pure geometry and randomness.
//
// World frame: the table is the plane y = 0, y points up (against gravity),
// the table centre is the origin. Objects stand with their canonical y axis
// along world y, so world_from_object is a yaw about y plus a translation
// that puts the bbox bottom on the table.
//
// Randomness (architecture.md): object i of frame k draws its shape from
// Rng::Derive(seed, {k, kShapeStream, i}); the layout and the camera from
// Rng::Derive(seed, {k, kLayoutStream}).

#include <vector>

#include "core/pose.h"
#include "scene/suite.h"
#include "shapes/deform.h"
#include "shapes/shape_instance.h"

namespace rbpsim::scene {

inline constexpr uint64_t kShapeStream = 0x54a9'0001;
inline constexpr uint64_t kLayoutStream = 0x1a70'0001;
inline constexpr uint64_t kOccluderStream = 0x0cc1'0001;

struct SceneObject {
  int instance_id = 0;  ///< 1-based, the value in instance maps and NOCS masks
  shapes::ShapeInstance shape;
  Pose world_from_object;
  double footprint_radius_m = 0;  ///< circle in the table plane that bounds the object
};

struct SampledScene {
  int frame = 0;
  CellSpec cell;
  Pose camera_from_world;
  std::vector<SceneObject> objects;
  Pose CameraFromObject(const SceneObject& o) const {
    return camera_from_world * o.world_from_object;
  }
};

/// Samples frame `frame` of `suite` (0 <= frame < NumFrames()). With
/// `imported` (one instance per suite.objects.meshes entry, see ImportMeshes)
/// objects are drawn from those meshes instead of the generators.
SampledScene SampleScene(const Suite& suite, int frame,
                         const std::vector<shapes::ShapeInstance>* imported = nullptr);

/// Imports suite.objects.meshes (assimp via shapes::ImportMesh) into NOCS-frame
/// instances. The metric scale is redrawn per object around the category's
/// REAL275 mean size (x U[0.85, 1.15]), since file units are often arbitrary.
std::vector<shapes::ShapeInstance> ImportMeshes(const Suite& suite);

/// The camera pose looking from `eye` at `target` (world points), OpenCV
/// frame (z forward, y down as close to -world_up as the view allows), then
/// rolled by `roll` radians about the optical axis. Returns world_from_camera.
Pose LookAt(const Vec3d& eye, const Vec3d& target, double roll);

/// The A1/linear/A2 sampling ranges for a strength (1 = shapes' defaults).
shapes::DeformationOptions DeformationOptionsFor(double strength);

/// `shape` (of `category`) deformed as a cell says, drawing from `rng`:
/// `mode` with `options` (kNone: none; laptops only with an articulation,
/// which A2 needs and imported meshes lack), then, for laptops with an
/// articulation and a `lid_angle_deg` range (degrees; null: as generated),
/// the lid turned to an opening angle drawn uniformly from it. The sampler
/// and src/coverage's shape distributions both deform through it.
shapes::ShapeInstance DeformLikeCell(shapes::ShapeInstance shape, Category category,
                                     shapes::DeformMode mode,
                                     const shapes::DeformationOptions& options,
                                     const Range* lid_angle_deg, Rng& rng);

}  // namespace rbpsim::scene
