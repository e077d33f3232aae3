// Scene-suite YAML parsing (schema: scenes/README.md).

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/fs.h"
#include "scene/suite.h"
#include "scene/yaml_reader.h"

namespace rbpsim::scene {
namespace {

// Re-throws an options Check() failure at the node that configured it.
template <typename Options>
void CheckAt(const Options& options, const YamlMap& map, const std::string& key) {
  try {
    options.Check();
  } catch (const InputError& e) {
    YamlFail(map.file(), map.node(), map.Key(key), e.what());
  }
}

Camera ParseCamera(YamlMap m) {
  Camera camera = Camera::Real275();
  const bool has_preset = m.Has("preset"), has_k = m.Has("K");
  if (has_preset && has_k) m.Fail("K", "give either preset or K, not both");
  if (has_preset) {
    const std::string preset = m.String("preset", "real275", {"real275", "camera25"});
    camera = Camera::FromPreset(preset);
  }
  if (has_k) {
    const std::vector<double> k = m.Doubles("K", 4, 9);
    if (k.size() == 4) {
      camera.fx = k[0];
      camera.fy = k[1];
      camera.cx = k[2];
      camera.cy = k[3];
    } else if (k.size() == 9) {
      if (k[1] != 0 || k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1)
        m.Fail("K", "a 3x3 K must be [fx, 0, cx, 0, fy, cy, 0, 0, 1]");
      camera.fx = k[0];
      camera.fy = k[4];
      camera.cx = k[2];
      camera.cy = k[5];
    } else {
      m.Fail("K", "expected [fx, fy, cx, cy] or 9 row-major values");
    }
    if (!(camera.fx > 0 && camera.fy > 0)) m.Fail("K", "focal lengths must be positive");
  }
  camera.width = m.Int("width", camera.width, 16, 8192);
  camera.height = m.Int("height", camera.height, 16, 8192);
  m.Finish();
  return camera;
}

DeformationSpec ParseDeformation(YamlMap m) {
  DeformationSpec d;
  const std::string mode = m.String("type", "none", {"none", "linear", "nonlinear"});
  d.mode = mode == "linear"      ? DeformMode::kLinear
           : mode == "nonlinear" ? DeformMode::kNonLinear
                                 : DeformMode::kNone;
  d.strength = m.Double("strength", 1.0, 0.0, 5.0);
  d.has_lid_angle = m.Has("lid_angle_deg");
  d.lid_angle_deg = m.RangeOf("lid_angle_deg", d.lid_angle_deg, 0.0, 180.0);
  m.Finish();
  return d;
}

ObjectSpec ParseObjects(YamlMap m) {
  ObjectSpec o;
  o.count = m.IntRangeOf("count", o.count, 1, 19);  // NOCS loaders assert < 20 ids per image
  if (m.Has("categories")) {
    const YAML::Node list = m.Get("categories");
    o.categories.clear();
    if (list.IsScalar() && list.Scalar() == "all") {
      o.categories.assign(kAllCategories.begin(), kAllCategories.end());
    } else if (list.IsSequence() && list.size() > 0) {
      for (const auto& item : list) {
        const std::string name = YamlString(m.file(), item, m.Key("categories"));
        try {
          o.categories.push_back(ParseCategory(name));
        } catch (const InputError& e) {
          YamlFail(m.file(), item, m.Key("categories"), e.what());
        }
      }
    } else {
      m.Fail("categories", "expected \"all\" or a non-empty list of category names");
    }
  }
  o.family = m.String("family", o.family, {"train", "heldout"});
  o.deformation = ParseDeformation(m.Map("deformation"));
  o.triangles = m.Int("triangles", o.triangles, 200, 500000);
  if (m.Has("meshes")) {
    const YAML::Node list = m.Get("meshes");
    if (!list.IsSequence() || list.size() == 0) m.Fail("meshes", "expected a non-empty list");
    const fs::path base = fs::path(m.file()).parent_path();
    for (size_t i = 0; i < list.size(); ++i) {
      YamlMap item(list[i], m.file(), fmt::format("{}[{}]", m.Key("meshes"), i));
      MeshSource source;
      const std::string category = item.String("category", "");
      if (category.empty()) item.Fail("category", "missing (every mesh needs its category)");
      try {
        source.category = ParseCategory(category);
      } catch (const InputError& e) {
        item.Fail("category", e.what());
      }
      const std::string file = item.String("file", "");
      if (file.empty()) item.Fail("file", "missing");
      fs::path path = file;
      if (path.is_relative()) path = base / path;
      if (!fs::is_regular_file(path))
        item.Fail("file", fmt::format("mesh file not found: {}", path.string()));
      source.path = path.string();
      item.Finish();
      o.meshes.push_back(source);
    }
  }
  m.Finish();
  return o;
}

TableSpec ParseTable(YamlMap m) {
  TableSpec t;
  if (m.Has("size")) {
    const std::vector<double> size = m.Doubles("size", 2, 2);
    if (!(size[0] >= 0.2 && size[0] <= 10 && size[1] >= 0.2 && size[1] <= 10))
      m.Fail("size", "table sides must lie in [0.2, 10] m");
    t.size_x_m = size[0];
    t.size_z_m = size[1];
  } else {
    m.Get("size");
  }
  t.spread_m = m.Double("spread", t.spread_m, 0.0, 2.0);
  t.min_gap_m = m.Double("min_gap", t.min_gap_m, 0.0, 0.5);
  t.background = m.Bool("background", t.background);
  m.Finish();
  return t;
}

CameraPoseSpec ParseCameraPose(YamlMap m) {
  CameraPoseSpec c;
  c.distance_m = m.RangeOf("distance", c.distance_m, 0.1, 10.0);
  c.elevation_deg = m.RangeOf("elevation_deg", c.elevation_deg, 1.0, 89.0);
  c.azimuth_deg = m.RangeOf("azimuth_deg", c.azimuth_deg, -360.0, 720.0);
  c.roll_deg = m.RangeOf("roll_deg", c.roll_deg, -45.0, 45.0);
  c.look_at_jitter_m = m.Double("look_at_jitter", c.look_at_jitter_m, 0.0, 1.0);
  m.Finish();
  return c;
}

OccluderSpec ParseOccluders(YamlMap m) {
  OccluderSpec o;
  o.probability = m.Double("probability", o.probability, 0.0, 1.0);
  o.visib_fract = m.RangeOf("visib_fract", o.visib_fract, 0.0, 1.0);
  o.shape = m.String("shape", o.shape, {"box", "cylinder"});
  o.max_tries = m.Int("max_tries", o.max_tries, 1, 200);
  m.Finish();
  return o;
}

std::unique_ptr<DepthStage> ParseStage(YamlMap m) {
  const std::string type = m.String("type", "",
                                    {"gaussian", "kinect", "disparity", "incidence_dropout",
                                     "edge_dropout", "shadow", "holes", "range_clip", "quantize"});
  if (type.empty()) m.Fail("type", "missing stage type");
  std::unique_ptr<DepthStage> stage;
  if (type == "gaussian") {
    GaussianNoiseOptions o;
    o.sigma_m = m.Double("sigma", o.sigma_m, 0.0, 1.0);
    CheckAt(o, m, "sigma");
    stage = MakeGaussianNoise(o);
  } else if (type == "kinect") {
    KinectNoiseOptions o;
    o.axial = m.Bool("axial", o.axial);
    o.lateral = m.Bool("lateral", o.lateral);
    o.max_angle_rad =
        m.Double("max_angle_deg", o.max_angle_rad * 180 / M_PI, 1.0, 89.0) * M_PI / 180;
    stage = MakeKinectNoise(o);
  } else if (type == "disparity") {
    DisparityQuantizationOptions o;
    o.baseline_m = m.Double("baseline", o.baseline_m, 0.001, 1.0);
    o.focal_px = m.Double("focal", o.focal_px, 0.0, 1e5);
    o.subpixel_steps = m.Double("subpixel_steps", o.subpixel_steps, 1.0, 1024.0);
    o.sigma_px = m.Double("sigma", o.sigma_px, 0.0, 10.0);
    stage = MakeDisparityQuantization(o);
  } else if (type == "incidence_dropout") {
    IncidenceDropoutOptions o;
    o.scale = m.Double("scale", o.scale, 0.0, 100.0);
    o.power = m.Double("power", o.power, 0.01, 100.0);
    stage = MakeIncidenceDropout(o);
  } else if (type == "edge_dropout") {
    EdgeDropoutOptions o;
    o.jump_m = m.Double("jump", o.jump_m, 1e-4, 10.0);
    o.prob = m.Double("prob", o.prob, 0.0, 1.0);
    o.width_px = m.Int("width", o.width_px, 1, 16);
    stage = MakeEdgeDropout(o);
  } else if (type == "shadow") {
    ShadowOptions o;
    o.baseline_m = m.Double("baseline", o.baseline_m, -1.0, 1.0);
    o.tolerance_m = m.Double("tolerance", o.tolerance_m, 0.0, 1.0);
    o.jump_m = m.Double("jump", o.jump_m, 1e-4, 10.0);
    stage = MakeShadow(o);
  } else if (type == "holes") {
    RandomHolesOptions o;
    o.mean_count = m.Double("count", o.mean_count, 0.0, 1000.0);
    const Range radius = m.RangeOf("radius_px", {o.radius_min_px, o.radius_max_px}, 0.5, 1000.0);
    o.radius_min_px = radius.lo;
    o.radius_max_px = radius.hi;
    o.pixel_prob = m.Double("pixel_prob", o.pixel_prob, 0.0, 1.0);
    stage = MakeRandomHoles(o);
  } else if (type == "range_clip") {
    RangeClipOptions o;
    const Range r = m.RangeOf("range", {o.min_m, o.max_m}, 0.0, 100.0);
    o.min_m = r.lo;
    o.max_m = r.hi;
    if (!(o.min_m < o.max_m)) m.Fail("range", "min must be below max");
    stage = MakeRangeClip(o);
  } else {
    QuantizeOptions o;
    o.step_m = m.Double("step", o.step_m, 1e-6, 1.0);
    stage = MakeQuantize(o);
  }
  m.Finish();
  return stage;
}

SensorSpec ParseSensor(YamlMap m) {
  SensorSpec s;
  s.level = m.Double("level", s.level, 0.0, 10.0);
  const bool has_preset = m.Has("preset"), has_stages = m.Has("stages");
  if (has_preset && has_stages) m.Fail("stages", "give either preset or stages, not both");
  const double range_min = m.Double("range_min", 0.25, 0.0, 10.0);
  const std::string preset = m.String("preset", "ideal", {"ideal", "kinect_v1"});
  if (preset == "kinect_v1") s.model = MakeKinectV1Model(range_min);
  if (has_stages) {
    const YAML::Node list = m.Get("stages");
    if (!list.IsSequence()) m.Fail("stages", "expected a list of stages");
    for (size_t i = 0; i < list.size(); ++i) {
      s.model.Add(
          ParseStage(YamlMap(list[i], m.file(), fmt::format("{}[{}]", m.Key("stages"), i))));
    }
  } else {
    m.Get("stages");
  }
  m.Finish();
  return s;
}

SegmentationSpec ParseSegmentation(YamlMap m) {
  SegmentationSpec s;
  s.level = m.Double("level", s.level, 0.0, 10.0);
  MaskErrorOptions& o = s.options;
  o.miss_prob = m.Double("miss_prob", o.miss_prob, 0.0, 1.0);
  o.min_visible_px = m.Int("min_visible_px", o.min_visible_px, 0, 1 << 24);
  const Range dilate = m.RangeOf("dilate_px", {o.dilate_min_px, o.dilate_max_px}, -100.0, 100.0);
  o.dilate_min_px = dilate.lo;
  o.dilate_max_px = dilate.hi;
  o.jitter_px = m.Double("jitter_px", o.jitter_px, 0.0, 50.0);
  o.jitter_scale_px = m.Double("jitter_scale_px", o.jitter_scale_px, 1.0, 1000.0);
  o.bleed_background_px = m.Double("bleed_background_px", o.bleed_background_px, 0.0, 100.0);
  o.bleed_behind_px = m.Double("bleed_behind_px", o.bleed_behind_px, 0.0, 100.0);
  CheckAt(o, m, "level");
  m.Finish();
  return s;
}

std::string Shortest(double x) { return fmt::format("{}", x); }

SweepAxis ParseAxis(const std::string& file, const std::string& name, const YAML::Node& values,
                    const std::string& key) {
  SweepAxis axis;
  axis.name = name;
  if (!values.IsSequence() || values.size() == 0)
    YamlFail(file, values, key, "expected a non-empty list of values");
  for (const auto& v : values) {
    if (name == "noise_level" || name == "mask_error" || name == "deform_strength") {
      const double x = YamlDouble(file, v, key);
      const double max = name == "deform_strength" ? 5.0 : 10.0;
      if (x < 0 || x > max)
        YamlFail(file, v, key, fmt::format("{} is out of range [0, {}]", x, max));
      axis.numbers.push_back(x);
      axis.labels.push_back(Shortest(x));
    } else if (name == "occlusion") {
      if (v.IsScalar() && v.Scalar() == "none") {
        axis.ranges.push_back({1.0, 1.0});
        axis.labels.push_back("none");
      } else {
        const Range r = YamlRange(file, v, key, 0.0, 1.0);
        axis.ranges.push_back(r);
        axis.labels.push_back(Shortest(r.lo) + ":" + Shortest(r.hi));
      }
    } else if (name == "lid_angle_deg") {
      const Range r = YamlRange(file, v, key, 0.0, 180.0);
      axis.ranges.push_back(r);
      axis.labels.push_back(Shortest(r.lo) + ":" + Shortest(r.hi));
    } else {  // family
      const std::string f = YamlString(file, v, key);
      if (f != "train" && f != "heldout")
        YamlFail(file, v, key, fmt::format("unknown family \"{}\" (expected train or heldout)", f));
      axis.names.push_back(f);
      axis.labels.push_back(f);
    }
  }
  return axis;
}

void ParseSweep(YamlMap m, Suite* suite) {
  const std::string mode = m.String("mode", "grid", {"grid", "each"});
  suite->sweep_mode = mode == "each" ? SweepMode::kEach : SweepMode::kGrid;
  YamlMap axes = m.Map("axes");
  // Axes in a fixed order, so cell order does not depend on the file's key order.
  for (const char* name :
       {"noise_level", "occlusion", "family", "deform_strength", "lid_angle_deg", "mask_error"}) {
    if (axes.Has(name)) {
      suite->axes.push_back(ParseAxis(m.file(), name, axes.Get(name), axes.Key(name)));
    } else {
      axes.Get(name);
    }
  }
  axes.Finish();
  m.Finish();
}

}  // namespace

Suite ParseSuite(const std::string& yaml_text, const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    ThrowInputError("{}:{}:{}: YAML syntax error: {}", path, e.mark.line + 1, e.mark.column + 1,
                    e.msg);
  }
  if (!root.IsMap()) ThrowInputError("{}: a scene suite must be a YAML map", path);
  YamlMap m(root, path, "");
  Suite suite;
  suite.path = path;
  suite.name = m.String("name", fs::path(path).stem().string());
  suite.seed = m.U64("seed", 0);
  suite.frames = m.Int("frames", suite.frames, 1, 10000000);
  suite.camera = ParseCamera(m.Map("camera"));
  suite.objects = ParseObjects(m.Map("objects"));
  suite.table = ParseTable(m.Map("table"));
  suite.camera_pose = ParseCameraPose(m.Map("camera_pose"));
  suite.occluders = ParseOccluders(m.Map("occluders"));
  suite.sensor = ParseSensor(m.Map("sensor"));
  suite.segmentation = ParseSegmentation(m.Map("segmentation"));
  ParseSweep(m.Map("sweep"), &suite);
  m.Finish();
  // CountCells saturates past the limit, so the product cannot overflow either.
  const int64_t cells = suite.CountCells();
  if (cells > Suite::kMaxFrames || suite.frames * cells > Suite::kMaxFrames)
    ThrowInputError("{}: {} frames per cell x {}{} sweep cells is more than the limit of {} frames",
                    path, suite.frames, cells > Suite::kMaxFrames ? "more than " : "",
                    std::min(cells, Suite::kMaxFrames), Suite::kMaxFrames);
  return suite;
}

Suite LoadSuite(const std::string& path) { return ParseSuite(ReadFile(path), path); }

}  // namespace rbpsim::scene
