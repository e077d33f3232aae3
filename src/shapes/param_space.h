#pragma once
// The parameter vector of each category's generator and its two families.
// Every parameter has a train range and a held-out range; for each category
// at least one parameter has DISJOINT ranges, so no held-out instance can be
// a train instance (src/shapes/README.md lists them all). Lengths are
// relative (the mesh is normalized afterwards); angles are in degrees.

#include <string>
#include <vector>

#include "core/category.h"
#include "core/rng.h"
#include "shapes/shape_instance.h"

namespace rbpsim::shapes {

struct ParamSpec {
  const char* name;
  double train_lo, train_hi;      ///< train family: uniform in [train_lo, train_hi]
  double heldout_lo, heldout_hi;  ///< held-out family: uniform in [heldout_lo, heldout_hi]
  const char* doc;
  bool Disjoint() const { return train_hi < heldout_lo || heldout_hi < train_lo; }
};

/// The parameter table of a category, in parameter-vector order.
const std::vector<ParamSpec>& ParamSpecs(Category c);

/// Samples a parameter vector uniformly from the family's box (one draw per
/// parameter, in table order).
std::vector<double> SampleParams(Category c, Family family, Rng& rng);

/// True when every parameter lies in the family's range.
bool InFamily(Category c, Family family, const std::vector<double>& params);

/// Throws InputError unless `params` has the category's length and finite
/// values inside the union of both families' ranges (the generator is only
/// guaranteed to give a valid closed mesh there).
void CheckParams(Category c, const std::vector<double>& params);

/// Each generator's parameters by name, one field per row of the category's
/// table (param_space.cc has their ranges and meanings). Read*Params fills
/// one from a parameter vector by looking every field up in the table by
/// its name, so the table's order fixes only the vector's order (and the
/// order SampleParams draws in), never which number a generator reads.
/// They check the vector's length (RBPSIM_CHECK: CheckParams validates
/// user input first).
struct BottleParams {
  double body_radius, shoulder_y, neck_radius, neck_length, shoulder_exponent, base_fillet,
      cap_radius;
};
struct BowlParams {
  double height, foot_radius, foot_height, wall_thickness, wall_exponent;
};
struct CameraParams {
  double body_depth, body_height, lens_radius, lens_length, lens_offset_z, grip_width, grip_depth,
      hump_height, hump_width, lens_front_ratio;
};
struct CanParams {
  double radius, bottom_taper_height, bottom_taper_inset, neck_height, neck_inset, rim_height,
      lid_recess;
};
struct LaptopParams {
  double base_depth, base_thickness, lid_length, lid_thickness, opening_angle_deg;
};
struct MugParams {
  double radius, taper, wall_thickness, handle_reach, handle_span, handle_center_y, handle_radius,
      handle_aspect, bottom_thickness;
};
BottleParams ReadBottleParams(const std::vector<double>& params);
BowlParams ReadBowlParams(const std::vector<double>& params);
CameraParams ReadCameraParams(const std::vector<double>& params);
CanParams ReadCanParams(const std::vector<double>& params);
LaptopParams ReadLaptopParams(const std::vector<double>& params);
MugParams ReadMugParams(const std::vector<double>& params);

/// The row of parameter `name` in the category's table; -1 when it has none.
int ParamIndex(Category c, const std::string& name);

}  // namespace rbpsim::shapes
