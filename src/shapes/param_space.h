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

}  // namespace rbpsim::shapes
