#include "dataset/nocs_writer.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "dataset/bop_png.h"
#include "dataset/image_io.h"

namespace rbpsim::dataset {

using nlohmann::json;

void NocsWriterOptions::Check() const {
  if (split.empty() || split.find('/') != std::string::npos)
    ThrowInputError("nocs: split must be a plain folder name (got \"{}\")", split);
  if (png_level < 0 || png_level > 9)
    ThrowInputError("nocs: PNG level must lie in [0, 9] (got {})", png_level);
}

Image<uint8_t> EncodeNocsCoord(const Image<float>& nocs, const LabelImage& ids) {
  RBPSIM_CHECK_EQ(nocs.channels, 3);
  Image<uint8_t> out(nocs.width, nocs.height, 3, 0);
  auto q = [](float x) {
    return static_cast<uint8_t>(std::lround(std::clamp(x, 0.0f, 1.0f) * 255));
  };
  for (size_t p = 0; p < ids.data.size(); ++p) {
    if (!ids.data[p]) continue;
    out.data[3 * p + 0] = q(nocs.data[3 * p + 0]);
    out.data[3 * p + 1] = q(nocs.data[3 * p + 1]);
    out.data[3 * p + 2] = q(1.0f - nocs.data[3 * p + 2]);  // the loader flips z back
  }
  return out;
}

Image<float> DecodeNocsCoord(const Image<uint8_t>& rgb) {
  RBPSIM_CHECK_EQ(rgb.channels, 3);
  Image<float> out(rgb.width, rgb.height, 3, 0.0f);
  for (size_t p = 0; p < rgb.PixelCount(); ++p) {
    const uint8_t* c = &rgb.data[3 * p];
    if (!c[0] && !c[1] && !c[2]) continue;
    out.data[3 * p + 0] = c[0] / 255.0f;
    out.data[3 * p + 1] = c[1] / 255.0f;
    out.data[3 * p + 2] = 1.0f - c[2] / 255.0f;
  }
  return out;
}

NocsWriter::NocsWriter(fs::path root, const NocsWriterOptions& options)
    : root_(std::move(root)), options_(options) {
  options_.Check();
}

fs::path NocsWriter::FrameStem(int folder, int im_id) const {
  return root_ / options_.split / fmt::format("{:05d}", folder) / fmt::format("{:04d}", im_id);
}

bool NocsWriter::FrameDone(int folder, int im_id) const {
  return fs::exists(FrameStem(folder, im_id).string() + "_gt.json");
}

void NocsWriter::WriteFrame(const scene::Observation& obs, int folder, int im_id,
                            FramePngs* pngs) const {
  FramePngs own(obs);
  if (!pngs) pngs = &own;
  const std::string stem = FrameStem(folder, im_id).string();
  fs::create_directories(FrameStem(folder, im_id).parent_path());
  const int w = obs.camera.width, h = obs.camera.height;
  RBPSIM_CHECK_LT(obs.objects.size(), 20u);  // NOCS loaders assert < 20 ids per image
  WriteFileAtomic(stem + "_depth.png", pngs->Depth(1.0, options_.png_level));
  Image<uint8_t> mask(w, h, 1, 255);
  const uint16_t* ids = obs.render.instance_ids.data.data();
  uint8_t* out = mask.data.data();  // raw pointers: see FramePngs::PredMask
  for (size_t p = 0; p < mask.data.size(); ++p)
    out[p] = ids[p] ? static_cast<uint8_t>(ids[p]) : 255;
  WriteFileAtomic(stem + "_mask.png", EncodePng8(mask, options_.png_level));
  WriteFileAtomic(
      stem + "_coord.png",
      EncodePng8(EncodeNocsCoord(obs.render.nocs, obs.render.instance_ids), options_.png_level));
  if (options_.write_exr) {
    WriteDepthExr(stem + "_depth.exr", obs.depth);
    WriteNocsExr(stem + "_coord.exr", obs.render.nocs);
  }
  std::string meta;
  json objects = json::array();
  for (size_t i = 0; i < obs.objects.size(); ++i) {
    const scene::ObjectTruth& t = obs.objects[i];
    const int cls_id = CategoryId(t.category) + 1;
    meta += fmt::format("{} {} {}\n", t.instance_id, cls_id, t.model_name);
    const scene::DetectedMask& det = obs.masks[i];
    if (options_.write_pred_masks && det.detected) {
      WriteFileAtomic(fmt::format("{}_pred_{}.png", stem, t.instance_id),
                      pngs->PredMask(i, options_.png_level));
    }
    const Mat3d& R = t.box.camera_from_object.R;
    const Vec3d& tr = t.box.camera_from_object.t;
    const auto& b = t.stats.bbox_visib;
    objects.push_back(
        {{"inst_id", t.instance_id},
         {"cls_id", cls_id},
         {"category", std::string(CategoryName(t.category))},
         {"model_name", t.model_name},
         {"rotation",
          {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)}},
         {"translation", {tr.x(), tr.y(), tr.z()}},
         {"size", {t.box.size.x(), t.box.size.y(), t.box.size.z()}},
         {"scale", t.scale},
         {"handle_visibility", t.handle_visible ? 1 : 0},
         {"visib_fract", t.stats.visib_fract},
         // SPD's bboxes are [y1, x1, y2, x2]; empty when invisible.
         {"bbox", b.empty() ? json::array({-1, -1, -1, -1})
                            : json::array({b.y, b.x, b.y + b.h, b.x + b.w})},
         {"detected", det.detected},
         {"factors", obs.cell.factors}});
  }
  WriteFileAtomic(stem + "_meta.txt", meta);
  const Camera& c = obs.camera;
  const json gt = {{"frame", obs.frame},
                   {"K", {c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0}},
                   {"width", c.width},
                   {"height", c.height},
                   {"objects", objects}};
  WriteFileAtomic(stem + "_gt.json", gt.dump(2));
}

}  // namespace rbpsim::dataset
