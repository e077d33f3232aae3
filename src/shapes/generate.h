#pragma once
// Procedural category instances (issue 2). Each category has a parametric
// generator (param_space.h lists the parameter vectors); an instance is
//   params ~ U(family box), scale ~ |MeanSizeReal(c)| * U(1 - j, 1 + j),
// drawn from the given Rng in that order, then meshed and normalized into the
// NOCS frame (shape_instance.h). The same Rng state gives the same bytes.
//
// Geometry: bottle, bowl and can are single closed surfaces of revolution
// about y. A mug is a cup (surface of revolution) plus a handle tube toward
// +x whose ends are buried in the cup wall; a camera is a body box plus lens
// barrel along +x, grip and viewfinder hump; a laptop is a base box in the xz
// plane plus a lid box hinged along z. Multi-part objects are therefore
// several closed shells that may intersect; every shell is watertight (each
// edge in exactly two faces), consistently oriented and of positive volume
// (mesh_topology.h checks exactly that), which is what a ray caster needs.

#include <vector>

#include "core/category.h"
#include "core/rng.h"
#include "shapes/shape_instance.h"

namespace rbpsim::shapes {

struct GeneratorOptions {
  /// Approximate triangle count per instance (the result lands within about
  /// +-25 %; the manifest records the exact count).
  int target_triangles = 10000;
  /// Relative half-width of the metric-scale jitter around the REAL mean size's diagonal.
  double scale_jitter = 0.15;
  void Check() const;  ///< throws InputError on out-of-range values
};

/// Samples and builds one instance of `category` from `family`.
ShapeInstance Generate(Category category, Family family, Rng& rng,
                       const GeneratorOptions& options = {});

/// Builds the instance for given parameters (CheckParams) and metric
/// diagonal `scale` (m). `family` is recorded as given.
ShapeInstance GenerateFromParams(Category category, Family family,
                                 const std::vector<double>& params, double scale,
                                 const GeneratorOptions& options = {});

}  // namespace rbpsim::shapes
