#include "scene/suite.h"

#include "core/error.h"

namespace rbpsim::scene {
namespace {

void ApplyAxisValue(const SweepAxis& axis, size_t i, CellSpec* cell) {
  cell->factors[axis.name] = axis.labels[i];
  if (axis.name == "noise_level") {
    cell->noise_level = axis.numbers[i];
  } else if (axis.name == "mask_error") {
    cell->mask_level = axis.numbers[i];
  } else if (axis.name == "occlusion") {
    if (axis.labels[i] == "none") {
      cell->occluders.probability = 0.0;
    } else {
      cell->occluders.probability = 1.0;
      cell->occluders.visib_fract = axis.ranges[i];
    }
  } else if (axis.name == "family") {
    cell->family = axis.names[i];
  } else if (axis.name == "deform_strength") {
    cell->deformation.strength = axis.numbers[i];
    // Sweeping strength means deforming; A1 is the paper's general case.
    if (cell->deformation.mode == DeformMode::kNone)
      cell->deformation.mode = DeformMode::kNonLinear;
  } else if (axis.name == "lid_angle_deg") {
    cell->deformation.has_lid_angle = true;
    cell->deformation.lid_angle_deg = axis.ranges[i];
  } else {
    RBPSIM_CHECK(false && "unknown sweep axis");
  }
}

}  // namespace

const char* DeformModeName(DeformMode mode) {
  switch (mode) {
    case DeformMode::kLinear:
      return "linear";
    case DeformMode::kNonLinear:
      return "nonlinear";
    default:
      return "none";
  }
}

int Suite::NumCells() const {
  if (axes.empty()) return 1;
  int n = sweep_mode == SweepMode::kGrid ? 1 : 0;
  for (const SweepAxis& axis : axes) {
    n = sweep_mode == SweepMode::kGrid ? n * static_cast<int>(axis.size())
                                       : n + static_cast<int>(axis.size());
  }
  return n;
}

std::vector<CellSpec> Suite::Cells() const {
  CellSpec base;
  base.noise_level = sensor.level;
  base.mask_level = segmentation.level;
  base.occluders = occluders;
  base.family = objects.family;
  base.deformation = objects.deformation;
  std::vector<CellSpec> cells;
  if (axes.empty()) {
    cells.push_back(base);
  } else if (sweep_mode == SweepMode::kEach) {
    for (const SweepAxis& axis : axes) {
      for (size_t i = 0; i < axis.size(); ++i) {
        CellSpec cell = base;
        cell.factors["axis"] = axis.name;
        ApplyAxisValue(axis, i, &cell);
        cells.push_back(cell);
      }
    }
  } else {
    // Odometer over the axes, the last axis fastest.
    std::vector<size_t> index(axes.size(), 0);
    while (true) {
      CellSpec cell = base;
      for (size_t a = 0; a < axes.size(); ++a) ApplyAxisValue(axes[a], index[a], &cell);
      cells.push_back(cell);
      int a = static_cast<int>(axes.size()) - 1;
      while (a >= 0 && ++index[a] == axes[a].size()) index[a--] = 0;
      if (a < 0) break;
    }
  }
  for (size_t i = 0; i < cells.size(); ++i) cells[i].index = static_cast<int>(i);
  return cells;
}

CellSpec Suite::CellOfFrame(int frame) const {
  RBPSIM_CHECK_GE(frame, 0);
  RBPSIM_CHECK_LT(frame, NumFrames());
  return Cells()[frame / frames];
}

}  // namespace rbpsim::scene
