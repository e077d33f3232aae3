#pragma once
// One generated (or imported) category instance: geometry in the NOCS frame
// plus everything needed to reproduce and label it. This is what the renderer
// and the scene sampler consume.
//
// Frames and units (architecture.md): `mesh` lies in the object's NOCS frame,
// i.e. its tight bounding box is centred at the origin with diagonal 1, y up;
// the per-point NOCS coordinate is p + 0.5. The metric object is
// `scale * mesh` (metres), so `size = scale * (bbox extents of mesh)`.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/category.h"
#include "core/mesh.h"
#include "core/types.h"

namespace rbpsim::shapes {

/// Parameter-space family: disjoint regions so generalization to unseen
/// shapes can be measured (see param_space.h and src/shapes/README.md).
enum class Family : int { kTrain = 0, kHeldOut = 1 };
std::string_view FamilyName(Family f);      ///< "train" or "heldout"
Family ParseFamily(std::string_view text);  ///< throws InputError otherwise

/// Per-face part ids (ShapeInstance::face_part). Every part is its own closed
/// shell, so a part id is also constant over each vertex.
enum Part : uint8_t {
  kPartBody = 0,        ///< bottle, bowl, can, mug cup, camera body, laptop base
  kPartHandle = 1,      ///< mug handle
  kPartLens = 1,        ///< camera lens barrel (along +x)
  kPartGrip = 2,        ///< camera grip
  kPartViewfinder = 3,  ///< camera viewfinder hump / flash
  kPartLid = 1,         ///< laptop lid (screen)
};

/// Which deformation was applied (deform.h). kLinear and kNonLinear share one
/// formula (A1, of which linear is the gamma_min == gamma_max case).
enum class DeformKind : int { kNone = 0, kLinear = 1, kNonLinear = 2, kLidRotation = 3 };
std::string_view DeformKindName(DeformKind k);  ///< "none", "linear", "nonlinear", "lid_rotation"
DeformKind ParseDeformKind(std::string_view text);

/// Everything needed to replay a deformation (deform.h documents the maths).
struct DeformationRecord {
  DeformKind kind = DeformKind::kNone;
  /// A1 / linear: the scaled axis (0 = x for camera, 1 = y otherwise).
  int axis = 1;
  /// A1: scale gamma_min at the centre of `axis`, gamma_max at its ends (Eq. 7).
  double gamma_min = 1.0;
  double gamma_max = 1.0;
  /// A1 / linear: scale of the two other axes (the entry at `axis` is unused, 1).
  Vec3d gamma = Vec3d::Ones();
  /// A2: rotation added to the laptop opening angle about the hinge (rad), as applied.
  double lid_angle = 0.0;
  /// Renormalization found after deforming: p_new = (p_deformed - center) / diag,
  /// in units of the pre-deformation NOCS frame. Identity for kNone.
  Vec3d center = Vec3d::Zero();
  double diag = 1.0;
};

/// Laptop articulation, NOCS frame of the instance (empty for other categories).
/// The hinge axis is parallel to z through `hinge`; the lid turns in the xy plane.
/// Base points satisfy x > hinge.x and y < hinge.y; lid points never do while
/// the opening angle is in [0, pi] (a small gap keeps both strict), which is how
/// point clouds without part labels are split into base and lid.
struct Articulation {
  bool valid = false;
  Vec3d hinge = Vec3d::Zero();
  double opening_angle = 0.0;     ///< rad, 0 = closed, pi/2 = lid vertical
  Vec3d base_lo = Vec3d::Zero();  ///< base bounding box
  Vec3d base_hi = Vec3d::Zero();
  std::array<Vec3d, 8> lid_corners{};  ///< the lid is a box: its 8 corners bound it exactly
};

struct ShapeInstance {
  Category category = Category::kBottle;
  Family family = Family::kTrain;
  std::vector<double> params;      ///< category parameter vector (ParamSpecs(category))
  TriangleMesh mesh;               ///< NOCS frame, bbox centred, diagonal 1
  std::vector<uint8_t> face_part;  ///< one Part per face of `mesh`
  Vec3d size = Vec3d::Zero();      ///< metric bbox extents (x, y, z), metres
  double scale = 0.0;              ///< metric bbox diagonal, metres (= size.norm())
  DeformationRecord deformation;
  Articulation articulation;  ///< laptops only
};

}  // namespace rbpsim::shapes
