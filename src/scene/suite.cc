#include "scene/suite.h"

#include <algorithm>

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

int64_t Suite::CountCells() const {
  if (axes.empty()) return 1;
  int64_t n = sweep_mode == SweepMode::kGrid ? 1 : 0;
  for (const SweepAxis& axis : axes) {
    const int64_t size = static_cast<int64_t>(axis.size());
    // n stays <= kMaxFrames + 1 (< 2^27) and a YAML list is far shorter than
    // 2^36 values, so neither step overflows.
    n = sweep_mode == SweepMode::kGrid ? n * size : n + size;
    n = std::min(n, kMaxFrames + 1);
  }
  return n;
}

int Suite::NumCells() const {
  const int64_t n = CountCells();
  RBPSIM_CHECK_LE(n, kMaxFrames);
  return static_cast<int>(n);
}

int Suite::NumFrames() const {
  const int64_t n = static_cast<int64_t>(frames) * CountCells();
  RBPSIM_CHECK_LE(n, kMaxFrames);
  return static_cast<int>(n);
}

CellSpec Suite::Cell(int index) const {
  RBPSIM_CHECK_GE(index, 0);
  RBPSIM_CHECK_LT(index, NumCells());
  CellSpec cell;
  cell.index = index;
  cell.noise_level = sensor.level;
  cell.mask_level = segmentation.level;
  cell.occluders = occluders;
  cell.family = objects.family;
  cell.deformation = objects.deformation;
  if (axes.empty()) return cell;
  if (sweep_mode == SweepMode::kEach) {
    // One axis at a time, in axis order.
    size_t i = static_cast<size_t>(index);
    size_t a = 0;
    while (i >= axes[a].size()) i -= axes[a++].size();
    cell.factors["axis"] = axes[a].name;
    ApplyAxisValue(axes[a], i, &cell);
    return cell;
  }
  // Grid: an odometer over the axes, the last axis fastest.
  std::vector<size_t> digit(axes.size());
  size_t rest = static_cast<size_t>(index);
  for (size_t a = axes.size(); a-- > 0;) {
    digit[a] = rest % axes[a].size();
    rest /= axes[a].size();
  }
  for (size_t a = 0; a < axes.size(); ++a) ApplyAxisValue(axes[a], digit[a], &cell);
  return cell;
}

std::vector<CellSpec> Suite::Cells() const {
  std::vector<CellSpec> cells;
  const int n = NumCells();
  cells.reserve(n);
  for (int i = 0; i < n; ++i) cells.push_back(Cell(i));
  return cells;
}

CellSpec Suite::CellOfFrame(int frame) const {
  RBPSIM_CHECK_GE(frame, 0);
  RBPSIM_CHECK_LT(frame, NumFrames());
  return Cell(frame / frames);
}

}  // namespace rbpsim::scene
