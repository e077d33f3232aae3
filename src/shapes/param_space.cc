#include "shapes/param_space.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <utility>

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

// A struct P filled from a category's parameter vector by name: `fields`
// pairs every row's name with its member. Each row must be named exactly
// once (checked), so a row added to a table without its field, or a field
// bound twice, fails the first generator call instead of shifting meanings.
template <typename P>
P ReadByName(Category c, const std::vector<double>& params,
             std::initializer_list<std::pair<const char*, double P::*>> fields) {
  const auto& specs = ParamSpecs(c);
  RBPSIM_CHECK_EQ(params.size(), specs.size());
  RBPSIM_CHECK_EQ(fields.size(), specs.size());
  std::vector<int> bound(specs.size(), 0);
  P p{};
  for (const auto& [name, member] : fields) {
    const int i = ParamIndex(c, name);
    RBPSIM_CHECK_GE(i, 0);
    RBPSIM_CHECK_EQ(++bound[i], 1);
    p.*member = params[i];
  }
  return p;
}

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

int ParamIndex(Category c, const std::string& name) {
  const auto& specs = ParamSpecs(c);
  for (size_t i = 0; i < specs.size(); ++i) {
    if (name == specs[i].name) return static_cast<int>(i);
  }
  return -1;
}

BottleParams ReadBottleParams(const std::vector<double>& params) {
  using P = BottleParams;
  return ReadByName<P>(Category::kBottle, params,
                       {{"body_radius", &P::body_radius},
                        {"shoulder_y", &P::shoulder_y},
                        {"neck_radius", &P::neck_radius},
                        {"neck_length", &P::neck_length},
                        {"shoulder_exponent", &P::shoulder_exponent},
                        {"base_fillet", &P::base_fillet},
                        {"cap_radius", &P::cap_radius}});
}

BowlParams ReadBowlParams(const std::vector<double>& params) {
  using P = BowlParams;
  return ReadByName<P>(Category::kBowl, params,
                       {{"height", &P::height},
                        {"foot_radius", &P::foot_radius},
                        {"foot_height", &P::foot_height},
                        {"wall_thickness", &P::wall_thickness},
                        {"wall_exponent", &P::wall_exponent}});
}

CameraParams ReadCameraParams(const std::vector<double>& params) {
  using P = CameraParams;
  return ReadByName<P>(Category::kCamera, params,
                       {{"body_depth", &P::body_depth},
                        {"body_height", &P::body_height},
                        {"lens_radius", &P::lens_radius},
                        {"lens_length", &P::lens_length},
                        {"lens_offset_z", &P::lens_offset_z},
                        {"grip_width", &P::grip_width},
                        {"grip_depth", &P::grip_depth},
                        {"hump_height", &P::hump_height},
                        {"hump_width", &P::hump_width},
                        {"lens_front_ratio", &P::lens_front_ratio}});
}

CanParams ReadCanParams(const std::vector<double>& params) {
  using P = CanParams;
  return ReadByName<P>(Category::kCan, params,
                       {{"radius", &P::radius},
                        {"bottom_taper_height", &P::bottom_taper_height},
                        {"bottom_taper_inset", &P::bottom_taper_inset},
                        {"neck_height", &P::neck_height},
                        {"neck_inset", &P::neck_inset},
                        {"rim_height", &P::rim_height},
                        {"lid_recess", &P::lid_recess}});
}

LaptopParams ReadLaptopParams(const std::vector<double>& params) {
  using P = LaptopParams;
  return ReadByName<P>(Category::kLaptop, params,
                       {{"base_depth", &P::base_depth},
                        {"base_thickness", &P::base_thickness},
                        {"lid_length", &P::lid_length},
                        {"lid_thickness", &P::lid_thickness},
                        {"opening_angle_deg", &P::opening_angle_deg}});
}

MugParams ReadMugParams(const std::vector<double>& params) {
  using P = MugParams;
  return ReadByName<P>(Category::kMug, params,
                       {{"radius", &P::radius},
                        {"taper", &P::taper},
                        {"wall_thickness", &P::wall_thickness},
                        {"handle_reach", &P::handle_reach},
                        {"handle_span", &P::handle_span},
                        {"handle_center_y", &P::handle_center_y},
                        {"handle_radius", &P::handle_radius},
                        {"handle_aspect", &P::handle_aspect},
                        {"bottom_thickness", &P::bottom_thickness}});
}

}  // namespace rbpsim::shapes
