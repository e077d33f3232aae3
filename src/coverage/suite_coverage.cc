#include "coverage/suite_coverage.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>

#include "core/error.h"
#include "scene/sampler.h"
#include "shapes/mesh_import.h"
#include "shapes/param_space.h"

namespace rbpsim::coverage {
namespace {

shapes::DeformMode ToShapes(scene::DeformMode m) {
  switch (m) {
    case scene::DeformMode::kLinear:
      return shapes::DeformMode::kLinear;
    case scene::DeformMode::kNonLinear:
      return shapes::DeformMode::kNonLinear;
    default:
      return shapes::DeformMode::kNone;
  }
}

// The deformation a cell really applies (strength 0 deforms nothing).
shapes::DeformMode Effective(const scene::DeformationSpec& d) {
  return d.strength > 0 ? ToShapes(d.mode) : shapes::DeformMode::kNone;
}

uint64_t Fnv1a(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char c : text) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

std::string Num(double x) { return fmt::format("{:g}", x); }

// Laptop opening angles (deg) a family and deformation produce.
Interval OpeningRange(const std::string& family, const scene::DeformationSpec& d, bool meshes) {
  if (d.has_lid_angle) return {d.lid_angle_deg.lo, d.lid_angle_deg.hi};
  const shapes::ParamSpec& p = shapes::ParamSpecs(Category::kLaptop)[4];  // opening_angle_deg
  const bool heldout = shapes::ParseFamily(family) == shapes::Family::kHeldOut;
  Interval r = heldout ? Interval{p.heldout_lo, p.heldout_hi} : Interval{p.train_lo, p.train_hi};
  if (meshes) return r;  // imported laptops get no A2 (no articulation); angle unknown
  if (Effective(d) == shapes::DeformMode::kNonLinear) {
    const shapes::DeformationOptions o = scene::DeformationOptionsFor(d.strength);
    r.lo = std::max(o.min_opening_deg, r.lo - o.lid_delta_max_deg);
    r.hi = std::min(o.max_opening_deg, r.hi + o.lid_delta_max_deg);
  }
  return r;
}

}  // namespace

shapes::DeformMode ParseAugmentation(const std::string& text) {
  std::string s = text;
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  if (s == "none") return shapes::DeformMode::kNone;
  if (s == "linear") return shapes::DeformMode::kLinear;
  if (s == "nonlinear") return shapes::DeformMode::kNonLinear;
  ThrowInputError("--aug: unknown augmentation \"{}\" (expected none, linear, nonlinear or all)",
                  text);
}

const char* AugmentationName(shapes::DeformMode mode) {
  switch (mode) {
    case shapes::DeformMode::kLinear:
      return "linear";
    case shapes::DeformMode::kNonLinear:
      return "nonlinear";
    default:
      return "none";
  }
}

std::vector<shapes::ShapeInstance> ImportSuiteMeshes(const scene::Suite& suite) {
  std::vector<shapes::ShapeInstance> out;
  for (const scene::MeshSource& source : suite.objects.meshes) {
    try {
      out.push_back(shapes::InstanceFromImport(shapes::ImportMesh(source.path), source.category));
    } catch (const InputError& e) {
      ThrowInputError("{}: objects.meshes: {}", suite.path, e.what());
    }
  }
  return out;
}

ShapeDistribution TrainDistribution(const scene::Suite& train, shapes::DeformMode aug,
                                    std::vector<shapes::ShapeInstance> meshes) {
  ShapeDistribution d;
  d.family = shapes::ParseFamily(train.objects.family);
  d.meshes = std::move(meshes);
  const double strength = train.objects.deformation.strength;
  d.deform = strength > 0 ? aug : shapes::DeformMode::kNone;
  d.deform_options = scene::DeformationOptionsFor(strength);
  if (train.objects.deformation.has_lid_angle)
    d.lid_angle_deg = {train.objects.deformation.lid_angle_deg.lo,
                       train.objects.deformation.lid_angle_deg.hi};
  d.triangles = train.objects.triangles;
  return d;
}

std::string CellLabel(const scene::CellSpec& cell) {
  std::string out;
  for (const auto& [k, v] : cell.factors) {
    if (k == "axis") continue;
    out += (out.empty() ? "" : ", ") + k + "=" + v;
  }
  return out.empty() ? "base" : out;
}

std::vector<ShapeGroup> TestShapeGroups(const scene::Suite& test, Category category,
                                        const std::vector<shapes::ShapeInstance>& meshes) {
  const bool own_meshes =
      std::any_of(meshes.begin(), meshes.end(),
                  [&](const shapes::ShapeInstance& m) { return m.category == category; });
  std::vector<ShapeGroup> groups;
  for (int i = 0; i < test.NumCells(); ++i) {
    const scene::CellSpec cell = test.Cell(i);
    const scene::DeformationSpec& d = cell.deformation;
    const shapes::DeformMode mode = Effective(d);
    const bool lid = category == Category::kLaptop && d.has_lid_angle && !own_meshes;
    std::string key = own_meshes ? "meshes" : "family=" + cell.family;
    std::string label = own_meshes ? "meshes from files" : "family " + cell.family;
    if (mode != shapes::DeformMode::kNone) {
      key += fmt::format(";deform={};strength={}", AugmentationName(mode), Num(d.strength));
      const char* kind = mode == shapes::DeformMode::kLinear
                             ? "linear"
                             : (category == Category::kLaptop ? "A2" : "A1");
      label += fmt::format(", {} strength {}", kind, Num(d.strength));
    }
    if (lid) {
      key += fmt::format(";lid={}:{}", Num(d.lid_angle_deg.lo), Num(d.lid_angle_deg.hi));
      label += fmt::format(", lid {}-{} deg", Num(d.lid_angle_deg.lo), Num(d.lid_angle_deg.hi));
    }
    key += fmt::format(";triangles={}", test.objects.triangles);
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const ShapeGroup& g) { return g.key == key; });
    if (it != groups.end()) {
      it->cells.push_back(CellLabel(cell));
      continue;
    }
    ShapeGroup g;
    g.key = key;
    g.label = label;
    g.cells.push_back(CellLabel(cell));
    g.stream = Fnv1a(key);
    g.distribution.family = shapes::ParseFamily(cell.family);
    if (own_meshes) g.distribution.meshes = meshes;
    g.distribution.deform = mode;
    g.distribution.deform_options = scene::DeformationOptionsFor(d.strength);
    if (lid) g.distribution.lid_angle_deg = {d.lid_angle_deg.lo, d.lid_angle_deg.hi};
    g.distribution.triangles = test.objects.triangles;
    groups.push_back(std::move(g));
  }
  return groups;
}

namespace {

// Mask-error magnitudes at a segmentation level (scene/segmentation.h: the
// level scales every error).
struct MaskMagnitudes {
  Interval dilate;
  double jitter, bleed_background, bleed_behind, miss;
};
MaskMagnitudes Mask(const scene::MaskErrorOptions& o, double level) {
  return {{level * o.dilate_min_px, level * o.dilate_max_px},
          level * o.jitter_px,
          level * o.bleed_background_px,
          level * o.bleed_behind_px,
          std::min(1.0, level * o.miss_prob)};
}

std::vector<Interval> VisibSupport(const scene::OccluderSpec& o) {
  std::vector<Interval> out;
  if (o.probability > 0) out.push_back({o.visib_fract.lo, o.visib_fract.hi});
  if (o.probability < 1) out.push_back({1.0, 1.0});  // unoccluded by an occluder
  return out;
}

double SensorLevel(const scene::SensorSpec& s) { return s.model.size() == 0 ? 0.0 : s.level; }

}  // namespace

std::vector<FactorCoverage> CompareConditions(const scene::Suite& train, const scene::Suite& test,
                                              shapes::DeformMode aug) {
  std::vector<FactorCoverage> out;
  const scene::CellSpec train_cell = train.Cell(0);

  FactorCoverage noise{
      "noise_level", "x", {{SensorLevel(train.sensor), SensorLevel(train.sensor)}}, {}, ""};
  noise.note = fmt::format("sensor level; training model {}, test model {}{}",
                           train.sensor.model.Describe(), test.sensor.model.Describe(),
                           train.sensor.model.Describe() == test.sensor.model.Describe()
                               ? ""
                               : " (different models: levels are not comparable)");
  FactorCoverage visib{"visib_fract",
                       "",
                       VisibSupport(train.occluders),
                       {},
                       "target visible fraction of occluded objects (1 = no occluder)"};
  const MaskMagnitudes tm = Mask(train.segmentation.options, train.segmentation.level);
  FactorCoverage dilate{
      "mask.dilate_px", "px", {tm.dilate}, {}, "detector mask offset range (level x dilate_px)"};
  FactorCoverage jitter{"mask.jitter_px",
                        "px",
                        {{tm.jitter, tm.jitter}},
                        {},
                        "boundary jitter std (level x jitter_px)"};
  FactorCoverage bleed_bg{"mask.bleed_background_px",
                          "px",
                          {{tm.bleed_background, tm.bleed_background}},
                          {},
                          "growth into the background"};
  FactorCoverage bleed_behind{"mask.bleed_behind_px",
                              "px",
                              {{tm.bleed_behind, tm.bleed_behind}},
                              {},
                              "growth into objects behind"};
  FactorCoverage miss{
      "mask.miss_prob", "", {{tm.miss, tm.miss}}, {}, "missed-detection probability"};
  FactorCoverage distance{"camera_distance",
                          "m",
                          {{train.camera_pose.distance_m.lo, train.camera_pose.distance_m.hi}},
                          {},
                          ""};
  FactorCoverage elevation{
      "camera_elevation",
      "deg",
      {{train.camera_pose.elevation_deg.lo, train.camera_pose.elevation_deg.hi}},
      {},
      ""};
  const bool train_meshes = !train.objects.meshes.empty();
  const bool test_meshes = !test.objects.meshes.empty();
  scene::DeformationSpec train_deform = train_cell.deformation;
  train_deform.mode = aug == shapes::DeformMode::kLinear      ? scene::DeformMode::kLinear
                      : aug == shapes::DeformMode::kNonLinear ? scene::DeformMode::kNonLinear
                                                              : scene::DeformMode::kNone;
  const Interval train_opening = OpeningRange(train_cell.family, train_deform, train_meshes);
  FactorCoverage lid{
      "lid_angle_deg",
      "deg",
      {train_opening},
      {},
      "laptop opening angle: family range, widened by A2 when the augmentation is nonlinear"};
  const double s_train = train_deform.strength;
  auto strength_support = [&](shapes::DeformMode m) {
    return std::vector<Interval>{{0.0, (aug == m && s_train > 0) ? s_train : 0.0}};
  };
  FactorCoverage linear{"deform_strength.linear",
                        "x",
                        strength_support(shapes::DeformMode::kLinear),
                        {},
                        "FS-Net linear scaling; strength 1 = the training ranges"};
  FactorCoverage nonlinear{"deform_strength.nonlinear",
                           "x",
                           strength_support(shapes::DeformMode::kNonLinear),
                           {},
                           "A1 (A2 for laptops); strength 1 = the training ranges"};
  auto family_value = [](const std::string& f, bool meshes) {
    const double v =
        meshes ? 2.0 : (shapes::ParseFamily(f) == shapes::Family::kHeldOut ? 1.0 : 0.0);
    return std::vector<Interval>{{v, v}};
  };
  FactorCoverage family{"family",
                        "0 train, 1 heldout, 2 files",
                        family_value(train.objects.family, train_meshes),
                        {},
                        "shape source"};

  for (int i = 0; i < test.NumCells(); ++i) {
    const scene::CellSpec c = test.Cell(i);
    const std::string label = CellLabel(c);
    const double level = test.sensor.model.size() == 0 ? 0.0 : c.noise_level;
    noise.Add(label, {{level, level}});
    visib.Add(label, VisibSupport(c.occluders));
    const MaskMagnitudes m = Mask(test.segmentation.options, c.mask_level);
    dilate.Add(label, {m.dilate});
    jitter.Add(label, {{m.jitter, m.jitter}});
    bleed_bg.Add(label, {{m.bleed_background, m.bleed_background}});
    bleed_behind.Add(label, {{m.bleed_behind, m.bleed_behind}});
    miss.Add(label, {{m.miss, m.miss}});
    lid.Add(label, {OpeningRange(c.family, c.deformation, test_meshes)});
    const shapes::DeformMode mode = Effective(c.deformation);
    const double s = c.deformation.strength;
    linear.Add(label, {{0.0, mode == shapes::DeformMode::kLinear ? s : 0.0}});
    nonlinear.Add(label, {{0.0, mode == shapes::DeformMode::kNonLinear ? s : 0.0}});
    family.Add(label, family_value(c.family, test_meshes));
  }
  const std::string all = "all cells";
  distance.Add(all, {{test.camera_pose.distance_m.lo, test.camera_pose.distance_m.hi}});
  elevation.Add(all, {{test.camera_pose.elevation_deg.lo, test.camera_pose.elevation_deg.hi}});
  for (FactorCoverage* f : {&noise, &visib, &dilate, &jitter, &bleed_bg, &bleed_behind, &miss,
                            &distance, &elevation, &lid, &linear, &nonlinear, &family})
    out.push_back(std::move(*f));
  return out;
}

}  // namespace rbpsim::coverage
