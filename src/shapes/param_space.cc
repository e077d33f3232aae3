#include "shapes/param_space.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace rbpsim::shapes {
namespace {

// name, train lo/hi, held-out lo/hi, meaning. Lengths relative to the height
// (bottle, can, mug), the rim radius (bowl) or the width along z (camera, laptop).
const std::vector<ParamSpec> kBottle = {
    {"body_radius", 0.17, 0.22, 0.24, 0.30, "body radius / height"},
    {"shoulder_y", 0.45, 0.60, 0.45, 0.60, "height where the shoulder starts / height"},
    {"neck_radius", 0.28, 0.42, 0.46, 0.60, "neck radius / body radius"},
    {"neck_length", 0.10, 0.20, 0.10, 0.20, "neck length / height"},
    {"shoulder_exponent", 0.5, 1.5, 0.5, 1.5, "shoulder curve r = rn + (R-rn) cos(t pi/2)^k"},
    {"base_fillet", 0.05, 0.20, 0.05, 0.20, "bottom edge fillet radius / body radius"},
    {"cap_radius", 1.05, 1.25, 1.05, 1.25, "cap radius / neck radius"},
};
const std::vector<ParamSpec> kBowl = {
    {"height", 0.80, 1.00, 0.55, 0.75, "outer height / rim radius"},
    {"foot_radius", 0.35, 0.50, 0.35, 0.50, "foot ring outer radius / rim radius"},
    {"foot_height", 0.04, 0.10, 0.04, 0.10, "foot ring height / rim radius"},
    {"wall_thickness", 0.03, 0.06, 0.03, 0.06, "wall thickness / rim radius"},
    {"wall_exponent", 0.60, 1.00, 0.60, 1.00, "wall r = rf + (1-rf) sin(phi)^q"},
};
const std::vector<ParamSpec> kCamera = {
    {"body_depth", 0.25, 0.35, 0.38, 0.45, "body depth (x) / width"},
    {"body_height", 0.60, 0.72, 0.60, 0.72, "body height (y) / width"},
    {"lens_radius", 0.28, 0.38, 0.28, 0.38, "lens barrel radius / body height"},
    {"lens_length", 0.20, 0.30, 0.35, 0.45, "lens length beyond the body (x) / width"},
    {"lens_offset_z", -0.20, -0.10, -0.20, -0.10, "lens centre z / width"},
    {"grip_width", 0.15, 0.25, 0.15, 0.25, "grip width (z) / width"},
    {"grip_depth", 0.08, 0.15, 0.08, 0.15, "grip protrusion (x) / width"},
    {"hump_height", 0.08, 0.15, 0.08, 0.15, "viewfinder hump height (y) / width"},
    {"hump_width", 0.25, 0.40, 0.25, 0.40, "viewfinder hump width (z) / width"},
    {"lens_front_ratio", 1.05, 1.20, 1.05, 1.20, "front ring radius / barrel radius"},
};
const std::vector<ParamSpec> kCan = {
    {"radius", 0.20, 0.26, 0.30, 0.40, "radius / height"},
    {"bottom_taper_height", 0.03, 0.08, 0.03, 0.08, "bottom taper height / height"},
    {"bottom_taper_inset", 0.10, 0.20, 0.10, 0.20, "bottom radius inset / radius"},
    {"neck_height", 0.03, 0.07, 0.03, 0.07, "top neck height / height"},
    {"neck_inset", 0.05, 0.15, 0.05, 0.15, "top radius inset / radius"},
    {"rim_height", 0.010, 0.020, 0.010, 0.020, "lid rim height / height"},
    {"lid_recess", 0.010, 0.030, 0.010, 0.030, "lid recess depth below the rim / height"},
};
const std::vector<ParamSpec> kLaptop = {
    {"base_depth", 0.62, 0.75, 0.52, 0.60, "base depth (x) / width (z)"},
    {"base_thickness", 0.020, 0.035, 0.020, 0.035, "base thickness (y) / width"},
    {"lid_length", 0.90, 1.00, 0.90, 1.00, "lid length / base depth"},
    {"lid_thickness", 0.010, 0.020, 0.010, 0.020, "lid thickness / width"},
    {"opening_angle_deg", 105.0, 135.0, 75.0, 100.0, "angle between base and lid (deg)"},
};
const std::vector<ParamSpec> kMug = {
    {"radius", 0.55, 0.72, 0.40, 0.52, "outer top radius / height"},
    {"taper", 0.85, 1.00, 0.85, 1.00, "bottom radius / top radius"},
    {"wall_thickness", 0.04, 0.07, 0.04, 0.07, "wall thickness / height"},
    {"handle_reach", 0.25, 0.40, 0.25, 0.40, "handle protrusion beyond the wall (+x) / height"},
    {"handle_span", 0.50, 0.70, 0.50, 0.70, "vertical distance between attachments / height"},
    {"handle_center_y", 0.45, 0.55, 0.45, 0.55, "handle centre height / height"},
    {"handle_radius", 0.040, 0.060, 0.040, 0.060, "handle tube radius in the xy plane / height"},
    {"handle_aspect", 1.0, 1.6, 1.0, 1.6, "handle tube z radius / xy radius"},
    {"bottom_thickness", 0.05, 0.10, 0.05, 0.10, "bottom thickness / height"},
};

}  // namespace

const std::vector<ParamSpec>& ParamSpecs(Category c) {
  switch (c) {
    case Category::kBottle:
      return kBottle;
    case Category::kBowl:
      return kBowl;
    case Category::kCamera:
      return kCamera;
    case Category::kCan:
      return kCan;
    case Category::kLaptop:
      return kLaptop;
    case Category::kMug:
      return kMug;
  }
  RBPSIM_CHECK(false);
}

std::vector<double> SampleParams(Category c, Family family, Rng& rng) {
  std::vector<double> params;
  for (const ParamSpec& p : ParamSpecs(c)) {
    params.push_back(family == Family::kTrain ? rng.Uniform(p.train_lo, p.train_hi)
                                              : rng.Uniform(p.heldout_lo, p.heldout_hi));
  }
  return params;
}

bool InFamily(Category c, Family family, const std::vector<double>& params) {
  const auto& specs = ParamSpecs(c);
  if (params.size() != specs.size()) return false;
  for (size_t i = 0; i < specs.size(); ++i) {
    const double lo = family == Family::kTrain ? specs[i].train_lo : specs[i].heldout_lo;
    const double hi = family == Family::kTrain ? specs[i].train_hi : specs[i].heldout_hi;
    if (!(params[i] >= lo && params[i] <= hi)) return false;
  }
  return true;
}

void CheckParams(Category c, const std::vector<double>& params) {
  const auto& specs = ParamSpecs(c);
  if (params.size() != specs.size()) {
    ThrowInputError("{}: expected {} parameters, got {}", CategoryName(c), specs.size(),
                    params.size());
  }
  for (size_t i = 0; i < specs.size(); ++i) {
    const double lo = std::min(specs[i].train_lo, specs[i].heldout_lo);
    const double hi = std::max(specs[i].train_hi, specs[i].heldout_hi);
    if (!std::isfinite(params[i]) || params[i] < lo - 1e-9 || params[i] > hi + 1e-9) {
      ThrowInputError("{}: parameter {} = {} outside [{}, {}]", CategoryName(c), specs[i].name,
                      params[i], lo, hi);
    }
  }
}

}  // namespace rbpsim::shapes
