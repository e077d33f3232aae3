#include "coverage/breaking_axes.h"

#include <fmt/format.h>

#include <algorithm>

#include "core/error.h"

namespace rbpsim::coverage {
namespace {

constexpr double kVisibHalf = 0.1;
constexpr double kLidHalf = 15.0;

const scene::SweepAxis* FindAxis(const scene::Suite& test, const std::string& name) {
  for (const scene::SweepAxis& a : test.axes)
    if (a.name == name) return &a;
  return nullptr;
}

std::string Num(double x) { return fmt::format("{:g}", x); }

BreakingAxis Numeric(const std::string& name, const std::string& unit, double inside,
                     const std::vector<double>& test_values, double tolerance_share) {
  BreakingAxis a;
  a.name = a.label = name;
  a.unit = unit;
  a.inside = inside;
  double largest = inside;
  for (const double v : test_values) largest = std::max(largest, v);
  a.end = 2 * largest > inside ? 2 * largest : inside + 1;
  for (const double v : test_values)
    if (v > inside && v < a.end) a.grid.push_back(v);
  a.tolerance = tolerance_share * (a.end - a.inside);
  return a;
}

}  // namespace

std::vector<std::string> SweepAxisNames(const scene::Suite& test) {
  std::vector<std::string> out;
  for (const scene::SweepAxis& a : test.axes) out.push_back(a.name);
  return out;
}

std::vector<BreakingAxis> BreakingAxesFor(const scene::Suite& train, const scene::Suite& test,
                                          const std::string& name, double tolerance_share) {
  if (!(tolerance_share > 0 && tolerance_share <= 1))
    ThrowInputError("--tolerance must be in (0, 1] (a share of the searched range), got {}",
                    tolerance_share);
  const scene::SweepAxis* axis = FindAxis(test, name);
  if (!axis) ThrowInputError("--axis {}: {} has no such sweep axis", name, test.path);
  if (name == "noise_level")
    return {Numeric(name, "x", train.sensor.level, axis->numbers, tolerance_share)};
  if (name == "mask_error")
    return {Numeric(name, "x", train.segmentation.level, axis->numbers, tolerance_share)};
  if (name == "deform_strength") {
    const double s = train.objects.deformation.mode == scene::DeformMode::kNone
                         ? 0.0
                         : train.objects.deformation.strength;
    return {Numeric(name, "x", s, axis->numbers, tolerance_share)};
  }
  if (name == "occlusion") {
    BreakingAxis a;
    a.name = name;
    a.label = "occlusion (visib_fract)";
    a.unit = "visib";
    const scene::OccluderSpec& o = train.occluders;
    a.inside = o.probability > 0 ? o.visib_fract.Mid() : 1.0 - kVisibHalf;
    a.end = 0.1;
    for (const scene::Range& r : axis->ranges)
      if (r.hi > r.lo && r.Mid() < a.inside && r.Mid() > a.end) a.grid.push_back(r.Mid());
    a.tolerance = tolerance_share * (a.inside - a.end);
    return {a};
  }
  if (name == "lid_angle_deg") {
    BreakingAxis open, close;
    open.name = close.name = name;
    open.unit = close.unit = "deg";
    open.label = "lid_angle_deg (opening)";
    close.label = "lid_angle_deg (closing)";
    open.inside = close.inside = 90.0;
    open.end = 170.0;
    close.end = 10.0;
    for (const scene::Range& r : axis->ranges) {
      if (r.Mid() > open.inside && r.Mid() < open.end) open.grid.push_back(r.Mid());
      if (r.Mid() < close.inside && r.Mid() > close.end) close.grid.push_back(r.Mid());
    }
    open.tolerance = tolerance_share * (open.end - open.inside);
    close.tolerance = tolerance_share * (close.inside - close.end);
    return {open, close};
  }
  if (name == "family") {
    BreakingAxis a;
    a.name = a.label = name;
    a.categorical = true;
    a.inside = 0;
    a.end = 1;
    a.inside_label = train.objects.family;
    a.end_label = train.objects.family == "heldout" ? "train" : "heldout";
    return {a};
  }
  ThrowInputError("--axis {}: no breaking-point search is defined for this axis", name);
}

scene::Suite BreakingSuite(const scene::Suite& test, const BreakingAxis& axis, double value,
                           int batch, int frames) {
  scene::Suite s = test;
  s.axes.clear();
  s.sweep_mode = scene::SweepMode::kEach;
  s.frames = frames;
  // Batch b's seed, shared by every value of the axis (common random numbers).
  s.seed = test.seed + 0x9e3779b97f4a7c15ull * static_cast<uint64_t>(batch + 1);
  scene::SweepAxis a;
  a.name = axis.name;
  if (axis.categorical) {
    a.names = {value < 0.5 ? axis.inside_label : axis.end_label};
    a.labels = a.names;
  } else if (axis.name == "occlusion") {
    const scene::Range r{std::max(0.02, value - kVisibHalf), std::min(1.0, value + kVisibHalf)};
    a.ranges = {r};
    a.labels = {fmt::format("[{}, {}]", Num(r.lo), Num(r.hi))};
  } else if (axis.name == "lid_angle_deg") {
    const scene::Range r{std::max(0.5, value - kLidHalf), std::min(179.5, value + kLidHalf)};
    a.ranges = {r};
    a.labels = {fmt::format("[{}, {}]", Num(r.lo), Num(r.hi))};
    s.objects.categories = {Category::kLaptop};
  } else {
    a.numbers = {value};
    a.labels = {Num(value)};
  }
  s.axes = {a};
  s.name = fmt::format("{}@{}={}#{}", test.name, axis.name, a.labels[0], batch);
  return s;
}

}  // namespace rbpsim::coverage
