#include "dataset/bop_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "core/json_int.h"
#include "dataset/bop_png.h"
#include "dataset/reader_checks.h"

namespace rbpsim::dataset {
namespace {

using nlohmann::json;

json ParseJson(const fs::path& path) {
  try {
    return json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    ThrowInputError("{}: malformed JSON: {}", path.string(), e.what());
  }
}

// The cached per-scene JSON files of one scene.
struct SceneFiles {
  json camera, gt, info, extras;
};

// A visible or predicted mask, 0/1; it must cover the frame's camera image.
MaskImage LoadMask(const fs::path& path, const Camera& camera) {
  const Image<uint8_t> raw = DecodePng8(ReadFile(path), path.string());
  CheckImageMatchesCamera(raw, camera, 0, path.string());
  MaskImage mask(raw.width, raw.height, 1, 0);
  for (size_t p = 0; p < mask.data.size(); ++p) mask.data[p] = raw.data[p * raw.channels] > 127;
  return mask;
}

}  // namespace

BopReader::BopReader(fs::path root, BopReaderOptions options)
    : root_(std::move(root)), options_(std::move(options)) {
  const fs::path split = root_ / options_.split;
  if (!fs::is_directory(split))
    ThrowInputError("{}: not a BOP dataset (no {}/ folder)", root_.string(), options_.split);
  std::vector<std::string> scenes;
  for (const auto& entry : fs::directory_iterator(split))
    if (entry.is_directory()) scenes.push_back(entry.path().filename().string());
  std::sort(scenes.begin(), scenes.end());
  for (const std::string& scene : scenes) {
    const fs::path gt = split / scene / "scene_gt.json";
    if (!fs::exists(gt)) continue;  // unfinished scene
    std::vector<int> ids;
    // Named: a range-for over ParseJson(gt).items() would iterate a
    // destroyed temporary (only the items() proxy lives on; it crashed ~1 in 30 runs).
    const json scene_gt = ParseJson(gt);
    if (!scene_gt.is_object()) ThrowInputError("{}: expected an object of image ids", gt.string());
    for (const auto& [key, value] : scene_gt.items())
      ids.push_back(ParseIndex(key, gt.string() + ": image id"));
    std::sort(ids.begin(), ids.end());
    for (int id : ids) images_.emplace_back(scene, id);
  }
}

DatasetFrame BopReader::Read(const std::string& scene, int im_id) const {
  const fs::path dir = root_ / options_.split / scene;
  const std::string key = std::to_string(im_id);
  const json camera_all = ParseJson(dir / "scene_camera.json");
  const json gt_all = ParseJson(dir / "scene_gt.json");
  const fs::path info_path = dir / "scene_gt_info.json";
  const fs::path extras_path = dir / "scene_gt_rbpsim.json";
  const json info_all = fs::exists(info_path) ? ParseJson(info_path) : json::object();
  const json extras_all = fs::exists(extras_path) ? ParseJson(extras_path) : json::object();
  const fs::path models_path = root_ / "models" / "models_info.json";
  const json models = fs::exists(models_path) ? ParseJson(models_path) : json::object();
  const json cam_json = ParseJson(root_ / "camera.json");
  const std::string where = fmt::format("{} image {}", dir.string(), im_id);
  if (!camera_all.contains(key) || !gt_all.contains(key))
    ThrowInputError("{}: not in scene_camera/scene_gt", where);

  DatasetFrame frame;
  frame.scene = scene;
  frame.image_id = im_id;
  try {
    const json& cam = camera_all.at(key);
    const Mat3d K = Mat3RowMajor(cam.at("cam_K"), where + " cam_K");
    frame.camera.fx = K(0, 0);
    frame.camera.fy = K(1, 1);
    frame.camera.cx = K(0, 2);
    frame.camera.cy = K(1, 2);
    const std::string camera_path = (root_ / "camera.json").string();
    frame.camera.width = JsonInt(cam_json.at("width"), camera_path + ": width");
    frame.camera.height = JsonInt(cam_json.at("height"), camera_path + ": height");
    CheckCamera(frame.camera, where + " (K from scene_camera.json, size from camera.json)");
    const double depth_scale = cam.value("depth_scale", cam_json.value("depth_scale", 1.0));
    if (!(std::isfinite(depth_scale) && depth_scale > 0))
      ThrowInputError("{}: depth_scale must be positive, got {}", where, depth_scale);
    const fs::path depth_path = dir / "depth" / fmt::format("{:06d}.png", im_id);
    const Image<uint16_t> depth_png = DecodePng16(ReadFile(depth_path), depth_path.string());
    CheckImageMatchesCamera(depth_png, frame.camera, 1, depth_path.string());
    frame.depth = U16ToDepth(depth_png, depth_scale);
    const json& gts = gt_all.at(key);
    if (!gts.is_array()) ThrowInputError("{}: scene_gt.json entry is not a list", where);
    const json& infos = info_all.contains(key) ? info_all.at(key) : json::array();
    const json& extras = extras_all.contains(key) ? extras_all.at(key) : json::array();
    if (!infos.is_array() || !extras.is_array())
      ThrowInputError("{}: scene_gt_info.json / scene_gt_rbpsim.json entry is not a list", where);
    for (size_t i = 0; i < gts.size(); ++i) {
      const std::string what = fmt::format("{} object {}", where, i);
      DatasetObject o;
      o.instance_id = static_cast<int>(i) + 1;
      o.obj_id = JsonInt(gts[i].at("obj_id"), what + " obj_id");
      if (o.obj_id < 1) ThrowInputError("{}: obj_id {} (BOP ids start at 1)", what, o.obj_id);
      const Mat3d R = Mat3RowMajor(gts[i].at("cam_R_m2c"), what + " cam_R_m2c");
      const Vec3d t = Vec3(gts[i].at("cam_t_m2c"), what + " cam_t_m2c") / 1000.0;
      Box9D box;
      const std::string obj = std::to_string(o.obj_id);
      Vec3d centre = Vec3d::Zero();
      if (models.contains(obj)) {
        const json& m = models.at(obj);
        const std::string model = fmt::format("{}: obj_id {}", models_path.string(), obj);
        box.size =
            PositiveSize(Vec3d(m.at("size_x"), m.at("size_y"), m.at("size_z")), model) / 1000.0;
        const Vec3d lo(m.at("min_x"), m.at("min_y"), m.at("min_z"));
        if (!lo.allFinite()) ThrowInputError("{}: min_x/y/z must be finite", model);
        centre = lo / 1000.0 + 0.5 * box.size;
        if (m.contains("category")) {
          try {
            o.category = ParseCategory(m.at("category").get<std::string>());
          } catch (const InputError& e) {
            ThrowInputError("{}: {}", model, e.what());
          }
        }
      }
      const bool has_extras = i < extras.size();
      if (has_extras) centre.setZero();  // rbpsim models are centred on their NOCS box
      box.camera_from_object = Pose::FromRt(R, R * centre + t);
      if (i < infos.size()) o.visib_fract = infos[i].at("visib_fract").get<double>();
      if (has_extras) {
        const json& e = extras[i];
        const std::string extra =
            fmt::format("{}: image {} object {}", extras_path.string(), im_id, i);
        o.category = CategoryAt(JsonInt(e.at("category_id"), extra + " category_id"), extra);
        box.size = PositiveSize(Vec3(e.at("size"), extra + " size"), extra + " size");
        o.scale = e.at("scale").get<double>();
        o.handle_visible = e.at("handle_visible").get<bool>();
        o.factors = e.at("factors").get<std::map<std::string, std::string>>();
        frame.frame = JsonInt(e.at("frame"), extra + " frame");
      }
      if (auto it = options_.categories.find(o.obj_id); it != options_.categories.end())
        o.category = it->second;
      if (box.size.minCoeff() > 0) o.gt = box;
      if (options_.load_masks) {
        const std::string name = fmt::format("{:06d}_{:06d}.png", im_id, i);
        if (fs::exists(dir / "mask_visib" / name))
          o.mask_visib = LoadMask(dir / "mask_visib" / name, frame.camera);
        if (fs::exists(dir / "mask_pred" / name))
          o.mask_pred = LoadMask(dir / "mask_pred" / name, frame.camera);
      }
      frame.objects.push_back(std::move(o));
    }
  } catch (const json::exception& e) {
    ThrowInputError("{}: malformed BOP ground truth: {}", where, e.what());
  }
  return frame;
}

std::vector<ObjectSample> ToObjectSamples(const DatasetFrame& frame, bool use_pred_masks,
                                          int min_points) {
  std::vector<ObjectSample> out;
  const Camera& camera = frame.camera;
  // The readers check every image against the camera (InputError); here a
  // mismatch is a bug, and would read past the buffers.
  RBPSIM_CHECK_EQ(frame.depth.width, camera.width);
  RBPSIM_CHECK_EQ(frame.depth.height, camera.height);
  RBPSIM_CHECK_EQ(frame.depth.channels, 1);
  for (const DatasetObject& o : frame.objects) {
    const MaskImage& mask = use_pred_masks ? o.mask_pred : o.mask_visib;
    if (mask.empty() || !o.category) continue;
    RBPSIM_CHECK_EQ(mask.width, camera.width);
    RBPSIM_CHECK_EQ(mask.height, camera.height);
    RBPSIM_CHECK_EQ(mask.channels, 1);
    ObjectSample s;
    s.frame = frame.frame >= 0 ? frame.frame : frame.image_id;
    s.instance = o.instance_id;
    s.category = *o.category;
    s.gt = o.gt;
    s.handle_visible = o.handle_visible;
    s.factors = o.factors;
    std::vector<Vec3f> points;
    for (int v = 0; v < camera.height; ++v)
      for (int u = 0; u < camera.width; ++u) {
        const float z = frame.depth.at(u, v);
        if (mask.at(u, v) && z > 0) points.push_back(camera.Backproject(u, v, z).cast<float>());
      }
    if (static_cast<int>(points.size()) < std::max(1, min_points)) continue;
    s.points.resize(static_cast<Eigen::Index>(points.size()), 3);
    for (size_t i = 0; i < points.size(); ++i) s.points.row(i) = points[i].transpose();
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace rbpsim::dataset
