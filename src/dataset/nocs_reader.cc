#include "dataset/nocs_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "dataset/bop_png.h"

namespace rbpsim::dataset {

using nlohmann::json;

NocsReader::NocsReader(fs::path root, NocsReaderOptions options)
    : root_(std::move(root)), options_(std::move(options)) {
  const fs::path split = root_ / options_.split;
  if (!fs::is_directory(split))
    ThrowInputError("{}: not a NOCS-layout dataset (no {}/ folder)", root_.string(),
                    options_.split);
  for (const auto& folder : fs::directory_iterator(split)) {
    if (!folder.is_directory()) continue;
    for (const auto& file : fs::directory_iterator(folder.path())) {
      const std::string name = file.path().filename().string();
      if (name.size() == 13 && name.substr(4) == "_meta.txt") {
        images_.emplace_back(folder.path().filename().string(), std::stoi(name.substr(0, 4)));
      }
    }
  }
  std::sort(images_.begin(), images_.end());
}

NocsFrame NocsReader::Read(const std::string& folder, int im_id) const {
  const std::string stem =
      (root_ / options_.split / folder / fmt::format("{:04d}", im_id)).string();
  NocsFrame out;
  DatasetFrame& frame = out.frame;
  frame.scene = folder;
  frame.image_id = im_id;
  frame.camera = options_.camera;
  json gt;
  const std::string gt_path = stem + "_gt.json";
  if (fs::exists(gt_path)) {
    try {
      gt = json::parse(ReadFile(gt_path));
      const auto& k = gt.at("K");
      frame.camera.fx = k[0], frame.camera.cx = k[2], frame.camera.fy = k[4],
      frame.camera.cy = k[5];
      frame.camera.width = gt.at("width");
      frame.camera.height = gt.at("height");
      frame.frame = gt.value("frame", -1);
    } catch (const json::exception& e) {
      ThrowInputError("{}: malformed ground truth: {}", gt_path, e.what());
    }
  }
  // Depth: 16-bit mm, or CAMERA's 8-bit 3-channel split.
  const std::string depth_path = stem + "_depth.png";
  const std::string depth_bytes = ReadFile(depth_path);
  try {
    frame.depth = U16ToDepth(DecodePng16(depth_bytes, depth_path), 1.0);
  } catch (const InputError&) {
    const Image<uint8_t> rgb = DecodePng8(depth_bytes, depth_path);
    if (rgb.channels != 3)
      ThrowInputError("{}: expected 16-bit or 3-channel 8-bit depth", depth_path);
    Image<uint16_t> mm(rgb.width, rgb.height, 1, 0);
    for (size_t p = 0; p < mm.data.size(); ++p) {
      // cv2 BGR index [1] is G, [2] is R (file order R, G, B = our indices 0, 1, 2).
      const int v = rgb.data[3 * p + 1] * 256 + rgb.data[3 * p + 0];
      mm.data[p] = v == 32001 ? 0 : static_cast<uint16_t>(v);
    }
    frame.depth = U16ToDepth(mm, 1.0);
  }
  const std::string mask_path = stem + "_mask.png";
  const Image<uint8_t> mask_raw = DecodePng8(ReadFile(mask_path), mask_path);
  // cv2.imread(p)[:, :, 2] is the R channel (our index 0), or the gray value.
  auto mask_at = [&](size_t p) { return mask_raw.data[p * mask_raw.channels]; };
  if (options_.load_coord) {
    const std::string coord_path = stem + "_coord.png";
    out.coord = DecodeNocsCoord(DecodePng8(ReadFile(coord_path), coord_path));
  }
  std::istringstream meta(ReadFile(stem + "_meta.txt"));
  std::string line;
  int line_no = 0;
  while (std::getline(meta, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::vector<std::string> tokens;
    for (std::string t; ls >> t;) tokens.push_back(t);
    if (tokens.empty()) continue;
    if (tokens.size() < 3 || tokens.size() > 4)
      ThrowInputError("{}_meta.txt:{}: expected \"inst_id cls_id [synset] model\"", stem, line_no);
    DatasetObject o;
    int cls_id;
    try {
      o.instance_id = std::stoi(tokens[0]);
      cls_id = std::stoi(tokens[1]);
    } catch (const std::exception&) {
      ThrowInputError("{}_meta.txt:{}: ids must be integers", stem, line_no);
    }
    if (cls_id == 0) continue;  // distractor
    if (cls_id < 1 || cls_id > 6)
      ThrowInputError("{}_meta.txt:{}: cls_id {} not in 0-6", stem, line_no, cls_id);
    o.category = CategoryFromId(cls_id - 1);
    o.mask_visib = MaskImage(mask_raw.width, mask_raw.height, 1, 0);
    for (size_t p = 0; p < o.mask_visib.data.size(); ++p)
      o.mask_visib.data[p] = mask_at(p) == o.instance_id;
    const std::string pred_path = fmt::format("{}_pred_{}.png", stem, o.instance_id);
    if (fs::exists(pred_path)) {
      const Image<uint8_t> pred = DecodePng8(ReadFile(pred_path), pred_path);
      o.mask_pred = MaskImage(pred.width, pred.height, 1, 0);
      for (size_t p = 0; p < pred.PixelCount(); ++p)
        o.mask_pred.data[p] = pred.data[p * pred.channels] > 127;
    }
    if (gt.is_object()) {
      try {
        for (const json& g : gt.at("objects")) {
          if (g.at("inst_id").get<int>() != o.instance_id) continue;
          const auto& r = g.at("rotation");
          Mat3d R;
          for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = r[i].get<double>();
          const auto& t = g.at("translation");
          const auto& s = g.at("size");
          Box9D box;
          box.camera_from_object = Pose::FromRt(R, Vec3d(t[0], t[1], t[2]));
          box.size = Vec3d(s[0], s[1], s[2]);
          o.gt = box;
          o.scale = g.at("scale").get<double>();
          o.handle_visible = g.at("handle_visibility").get<int>() != 0;
          o.visib_fract = g.at("visib_fract").get<double>();
          o.factors = g.at("factors").get<std::map<std::string, std::string>>();
        }
      } catch (const json::exception& e) {
        ThrowInputError("{}: malformed ground truth: {}", gt_path, e.what());
      }
    }
    frame.objects.push_back(std::move(o));
  }
  return out;
}

}  // namespace rbpsim::dataset
