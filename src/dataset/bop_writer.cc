#include "dataset/bop_writer.h"

#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "dataset/bop_models.h"
#include "dataset/bop_png.h"

namespace rbpsim::dataset {
namespace {

using nlohmann::json;

json RowMajor(const Mat3d& R) {
  json out = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.push_back(R(r, c));
  return out;
}

json Millimetres(const Vec3d& t) { return {t.x() * 1000, t.y() * 1000, t.z() * 1000}; }

json Box(const renderer::PixelBox& b) { return {b.x, b.y, b.w, b.h}; }

json Json(const Camera& c) {
  return {{"cx", c.cx}, {"cy", c.cy},         {"fx", c.fx},
          {"fy", c.fy}, {"height", c.height}, {"width", c.width}};
}

std::string Id6(int id) { return fmt::format("{:06d}", id); }

// 0/255 image-size mask of the amodal silhouette (clipped to the image).
Image<uint8_t> AmodalInImage(const renderer::ObjectStats& s, int width, int height) {
  Image<uint8_t> out(width, height, 1, 0);
  const auto& box = s.amodal_box;
  // The mask's rows and columns inside the image, by raw pointers (see
  // FramePngs::PredMask).
  const int i0 = std::max(0, -box.x), i1 = std::min(s.amodal_mask.width, width - box.x);
  const int j0 = std::max(0, -box.y), j1 = std::min(s.amodal_mask.height, height - box.y);
  for (int j = j0; j < j1; ++j) {
    const uint8_t* in = &s.amodal_mask.at(0, j);
    uint8_t* row = &out.at(0, box.y + j);
    for (int i = i0; i < i1; ++i) row[box.x + i] = in[i] ? 255 : 0;
  }
  return out;
}

// 0/255 mask of the pixels labelled `s.instance_id`, which all lie in its
// bbox_visib (the visible pass's bounds of those labels).
Image<uint8_t> VisibleMask(const LabelImage& ids, const renderer::ObjectStats& s) {
  Image<uint8_t> out(ids.width, ids.height, 1, 0);
  const renderer::PixelBox& b = s.bbox_visib;
  if (b.empty()) return out;
  const int u0 = std::max(b.x, 0), u1 = std::min(b.x + b.w, ids.width);
  for (int v = std::max(b.y, 0); v < std::min(b.y + b.h, ids.height); ++v) {
    const uint16_t* in = &ids.at(0, v);
    uint8_t* row = &out.at(0, v);  // raw pointers: see FramePngs::PredMask
    for (int u = u0; u < u1; ++u) row[u] = in[u] == s.instance_id ? 255 : 0;
  }
  return out;
}

}  // namespace

void BopWriterOptions::Check() const {
  if (split.empty() || split.find('/') != std::string::npos)
    ThrowInputError("bop: split must be a plain folder name (got \"{}\")", split);
  if (png_level < 0 || png_level > 9)
    ThrowInputError("bop: PNG level must lie in [0, 9] (got {})", png_level);
  if (!(depth_scale > 0))
    ThrowInputError("bop: depth_scale must be positive (got {})", depth_scale);
}

int BopObjId(int frame, int instance_id) {
  RBPSIM_CHECK(instance_id >= 1 && instance_id < 20);
  return 20 * frame + instance_id;
}

BopWriter::BopWriter(fs::path root, const Camera& camera, const BopWriterOptions& options)
    : root_(std::move(root)), camera_(camera), options_(options) {
  options_.Check();
}

fs::path BopWriter::SceneDir(int scene_id) const { return root_ / options_.split / Id6(scene_id); }

void BopWriter::WriteCamera() const {
  json cam = Json(camera_);
  cam["depth_scale"] = options_.depth_scale;
  fs::create_directories(root_);
  WriteFileAtomic(root_ / "camera.json", cam.dump(2));
}

bool BopWriter::FrameDone(int scene_id, int im_id) const {
  return fs::exists(SceneDir(scene_id) / "rbpsim_frames" / (Id6(im_id) + ".json"));
}

void BopWriter::WriteFrame(const scene::Observation& obs, int scene_id, int im_id,
                           FramePngs* pngs) const {
  FramePngs own(obs);
  if (!pngs) pngs = &own;
  const fs::path dir = SceneDir(scene_id);
  for (const char* sub : {"depth", "mask", "mask_visib", "mask_pred", "rbpsim_frames"})
    fs::create_directories(dir / sub);
  if (options_.write_models) fs::create_directories(root_ / "models");
  const int w = obs.camera.width, h = obs.camera.height;
  const std::string im = Id6(im_id);
  WriteFileAtomic(dir / "depth" / (im + ".png"),
                  pngs->Depth(options_.depth_scale, options_.png_level));

  json gt = json::array(), info = json::array(), extras = json::array(), models = json::object();
  for (size_t i = 0; i < obs.objects.size(); ++i) {
    const scene::ObjectTruth& t = obs.objects[i];
    const std::string name = fmt::format("{}_{}.png", im, Id6(static_cast<int>(i)));
    WriteFileAtomic(dir / "mask" / name,
                    EncodePng8(AmodalInImage(t.stats, w, h), options_.png_level));
    WriteFileAtomic(dir / "mask_visib" / name,
                    EncodePng8(VisibleMask(obs.render.instance_ids, t.stats), options_.png_level));
    const scene::DetectedMask& det = obs.masks[i];
    if (options_.write_pred_masks && det.detected)
      WriteFileAtomic(dir / "mask_pred" / name, pngs->PredMask(i, options_.png_level));
    const int obj_id = BopObjId(obs.frame, t.instance_id);
    gt.push_back({{"obj_id", obj_id},
                  {"cam_R_m2c", RowMajor(t.box.camera_from_object.R)},
                  {"cam_t_m2c", Millimetres(t.box.camera_from_object.t)}});
    info.push_back({{"bbox_obj", Box(t.stats.bbox_obj)},
                    {"bbox_visib", Box(t.stats.bbox_visib)},
                    {"px_count_all", t.stats.px_count_all},
                    {"px_count_valid", t.px_count_valid},
                    {"px_count_visib", t.stats.px_count_visib},
                    {"visib_fract", t.stats.visib_fract}});
    extras.push_back({{"category", std::string(CategoryName(t.category))},
                      {"category_id", CategoryId(t.category)},
                      {"instance_id", t.instance_id},
                      {"size", {t.box.size.x(), t.box.size.y(), t.box.size.z()}},
                      {"scale", t.scale},
                      {"handle_visible", t.handle_visible},
                      {"detected", det.detected},
                      {"model_name", t.model_name},
                      {"factors", obs.cell.factors}});
    const TriangleMesh& mesh = obs.scene.objects[i].shape.mesh;
    TriangleMesh mesh_mm = mesh;
    const double to_mm = t.scale * 1000.0;
    for (Vec3f& v : mesh_mm.vertices) v = (v.cast<double>() * to_mm).cast<float>();
    json model = ModelInfo(mesh_mm, t.category);
    model["category"] = std::string(CategoryName(t.category));
    models[std::to_string(obj_id)] = model;
    if (options_.write_models) {
      WriteFileAtomic(root_ / "models" / fmt::format("obj_{}.ply", Id6(obj_id)),
                      EncodePly(mesh_mm, 1.0));
    }
  }
  const Pose& cw = obs.scene.camera_from_world;
  json camera = {{"cam_K", RowMajor(obs.camera.K())},
                 {"depth_scale", options_.depth_scale},
                 {"cam_R_w2c", RowMajor(cw.R)},
                 {"cam_t_w2c", Millimetres(cw.t)}};
  json fragment = {{"frame", obs.frame},    {"scene_camera", camera},    {"scene_gt", gt},
                   {"scene_gt_info", info}, {"scene_gt_rbpsim", extras}, {"models_info", models}};
  WriteFileAtomic(dir / "rbpsim_frames" / (im + ".json"), fragment.dump());
}

bool BopWriter::FinalizeScene(int scene_id, int expected_frames) const {
  for (int im = 0; im < expected_frames; ++im)
    if (!FrameDone(scene_id, im)) return false;
  const fs::path dir = SceneDir(scene_id);
  json camera = json::object(), gt = json::object(), info = json::object(), extras = json::object();
  for (int im = 0; im < expected_frames; ++im) {
    const fs::path path = dir / "rbpsim_frames" / (Id6(im) + ".json");
    const json f = json::parse(ReadFile(path));
    const std::string key = std::to_string(im);
    camera[key] = f.at("scene_camera");
    gt[key] = f.at("scene_gt");
    info[key] = f.at("scene_gt_info");
    json e = f.at("scene_gt_rbpsim");
    for (auto& entry : e) entry["frame"] = f.at("frame");
    extras[key] = e;
  }
  WriteFileAtomic(dir / "scene_camera.json", camera.dump(2));
  WriteFileAtomic(dir / "scene_gt.json", gt.dump(2));
  WriteFileAtomic(dir / "scene_gt_info.json", info.dump(2));
  WriteFileAtomic(dir / "scene_gt_rbpsim.json", extras.dump(2));
  return true;
}

bool BopWriter::FinalizeModels(const std::vector<std::pair<int, int>>& scenes) const {
  for (const auto& [scene_id, frames] : scenes)
    for (int im = 0; im < frames; ++im)
      if (!FrameDone(scene_id, im)) return false;
  json models = json::object();
  for (const auto& [scene_id, frames] : scenes) {
    for (int im = 0; im < frames; ++im) {
      const json f =
          json::parse(ReadFile(SceneDir(scene_id) / "rbpsim_frames" / (Id6(im) + ".json")));
      for (const auto& [key, value] : f.at("models_info").items()) models[key] = value;
    }
  }
  fs::create_directories(root_ / "models");
  WriteFileAtomic(root_ / "models" / "models_info.json", models.dump(2));
  return true;
}

}  // namespace rbpsim::dataset
