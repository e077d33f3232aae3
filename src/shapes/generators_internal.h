#pragma once
// Per-category mesh builders (generate.cc calls them). `res` scales every
// tessellation count; counts depend on `res` only, never on the parameters.

#include <vector>

#include "shapes/mesh_builder.h"
#include "shapes/param_space.h"
#include "shapes/shape_instance.h"

namespace rbpsim::shapes::internal {

/// Laptop articulation in build coordinates (before normalization).
struct BuildArticulation {
  Vec3d hinge = Vec3d::Zero();
  double opening_angle = 0.0;
  Vec3d base_lo, base_hi;
  std::array<Vec3d, 8> lid_corners{};
};

BuiltMesh BuildBottle(const BottleParams& p, double res);
BuiltMesh BuildBowl(const BowlParams& p, double res);
BuiltMesh BuildCan(const CanParams& p, double res);
BuiltMesh BuildMug(const MugParams& p, double res);
BuiltMesh BuildCamera(const CameraParams& p, double res);
BuiltMesh BuildLaptop(const LaptopParams& p, double res, BuildArticulation* art);

}  // namespace rbpsim::shapes::internal
