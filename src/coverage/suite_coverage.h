#pragma once
// From scene suites (scenes/README.md) to what coverage compares: the shape
// distribution of a training suite under an augmentation, the distinct shape
// distributions of a test suite's cells, and the condition factors.

#include <string>
#include <vector>

#include "coverage/conditions.h"
#include "coverage/shape_coverage.h"
#include "scene/suite.h"

namespace rbpsim::coverage {

/// The augmentation that replaces the training suite's deformation type
/// (its strength is kept): none, linear (FS-Net) or nonlinear (A1; A2 lid
/// rotation for laptops).
shapes::DeformMode ParseAugmentation(const std::string& text);  ///< InputError otherwise
const char* AugmentationName(shapes::DeformMode mode);

/// The training suite's shapes with `aug` in place of its deformation type.
/// `meshes`: the suite's imported objects.meshes (or empty).
ShapeDistribution TrainDistribution(const scene::Suite& train, shapes::DeformMode aug,
                                    std::vector<shapes::ShapeInstance> meshes);

/// Test cells that ask for the same shapes of one category, merged.
struct ShapeGroup {
  std::string key;    ///< stable description, also hashed into the test stream
  std::string label;  ///< for people: "family heldout", "A1 strength 2", "lid 30-60 deg"
  std::vector<std::string> cells;  ///< the test cells it stands for
  ShapeDistribution distribution;
  uint64_t stream = 0;  ///< FNV-1a of key: test shapes do not depend on cell order
};

/// The distinct shape distributions of `test`'s cells for `category`
/// (non-laptops ignore lid angles). `meshes`: the suite's imported meshes.
std::vector<ShapeGroup> TestShapeGroups(const scene::Suite& test, Category category,
                                        const std::vector<shapes::ShapeInstance>& meshes);

/// Label of a cell for people: its factors, "base" without any.
std::string CellLabel(const scene::CellSpec& cell);

/// Condition factors of `test` against `train` (trained with `aug`).
std::vector<FactorCoverage> CompareConditions(const scene::Suite& train, const scene::Suite& test,
                                              shapes::DeformMode aug);

/// Imports suite.objects.meshes as NOCS-frame instances (InputError naming the suite).
std::vector<shapes::ShapeInstance> ImportSuiteMeshes(const scene::Suite& suite);

}  // namespace rbpsim::coverage
