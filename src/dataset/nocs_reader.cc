#include "dataset/nocs_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/json_int.h"
#include "dataset/bop_png.h"
#include "dataset/reader_checks.h"

namespace rbpsim::dataset {

using nlohmann::json;

namespace {

// NOCS instance ids are mask values: 1-based, and 255 is the background.
constexpr int kMaxInstanceId = 254;

// "<4 digits>_meta.txt" -> the image id; other names are not NOCS frames.
int MetaImageId(const fs::path& file) {
  const std::string name = file.filename().string();
  return ParseIndex(name.substr(0, 4), file.string() + ": expected NNNN_meta.txt, image id");
}

// The bit depth in a PNG's IHDR (byte 24), 0 when `bytes` is not a PNG.
int PngBitDepth(const std::string& bytes) {
  if (bytes.size() < 25 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n", 8) != 0) return 0;
  return static_cast<unsigned char>(bytes[24]);
}

// This tool's <stem>_gt.json: intrinsics, image size and frame into `frame`;
// returns the parsed document (null when the file is absent).
json ReadGtJson(const std::string& path, DatasetFrame* frame) {
  if (!fs::exists(path)) return nullptr;
  json gt;
  try {
    gt = json::parse(ReadFile(path));
    const std::vector<double> k = Numbers(gt.at("K"), 9, path + ": K");
    frame->camera.fx = k[0];
    frame->camera.cx = k[2];
    frame->camera.fy = k[4];
    frame->camera.cy = k[5];
    frame->camera.width = JsonInt(gt.at("width"), path + ": width");
    frame->camera.height = JsonInt(gt.at("height"), path + ": height");
    frame->frame = gt.contains("frame") ? JsonInt(gt.at("frame"), path + ": frame") : -1;
    if (!gt.at("objects").is_array()) ThrowInputError("{}: objects: expected a list", path);
  } catch (const json::exception& e) {
    ThrowInputError("{}: malformed ground truth: {}", path, e.what());
  }
  CheckCamera(frame->camera, path);
  return gt;
}

// Depth: 16-bit mm, or CAMERA's 8-bit 3-channel split (cv2 [1]*256 + [2], 32001 -> 0).
DepthImage ReadDepth(const std::string& path, const Camera& camera) {
  const std::string bytes = ReadFile(path);
  if (PngBitDepth(bytes) != 8) {
    const Image<uint16_t> mm = DecodePng16(bytes, path);
    CheckImageMatchesCamera(mm, camera, 1, path);
    return U16ToDepth(mm, 1.0);
  }
  const Image<uint8_t> rgb = DecodePng8(bytes, path);
  if (rgb.channels != 3) ThrowInputError("{}: expected 16-bit or 3-channel 8-bit depth", path);
  CheckImageMatchesCamera(rgb, camera, 3, path);
  Image<uint16_t> mm(rgb.width, rgb.height, 1, 0);
  for (size_t p = 0; p < mm.data.size(); ++p) {
    // cv2 BGR index [1] is G, [2] is R (file order R, G, B = our indices 0, 1, 2).
    const int v = rgb.data[3 * p + 1] * 256 + rgb.data[3 * p + 0];
    mm.data[p] = v == 32001 ? 0 : static_cast<uint16_t>(v);
  }
  return U16ToDepth(mm, 1.0);
}

// Pose, size and the rest of the object `o.instance_id` from the parsed _gt.json.
void ApplyGroundTruth(const json& gt, const std::string& path, DatasetObject* o) {
  try {
    for (const json& g : gt.at("objects")) {
      if (JsonInt(g.at("inst_id"), path + ": inst_id") != o->instance_id) continue;
      const std::string what = fmt::format("{}: inst_id {}", path, o->instance_id);
      Box9D box;
      box.camera_from_object = Pose::FromRt(Mat3RowMajor(g.at("rotation"), what + " rotation"),
                                            Vec3(g.at("translation"), what + " translation"));
      box.size = PositiveSize(Vec3(g.at("size"), what + " size"), what + " size");
      o->gt = box;
      o->scale = g.at("scale").get<double>();
      o->handle_visible = JsonInt(g.at("handle_visibility"), what + " handle_visibility") != 0;
      o->visib_fract = g.at("visib_fract").get<double>();
      o->factors = g.at("factors").get<std::map<std::string, std::string>>();
    }
  } catch (const json::exception& e) {
    ThrowInputError("{}: malformed ground truth: {}", path, e.what());
  }
}

// An 8-bit PNG of the camera's size (and `channels` channels when > 0).
Image<uint8_t> ReadPng8(const std::string& path, const Camera& camera, int channels) {
  Image<uint8_t> image = DecodePng8(ReadFile(path), path);
  CheckImageMatchesCamera(image, camera, channels, path);
  return image;
}

// Pixels of instance `id` in the instance mask: cv2.imread(p)[:, :, 2] is the
// R channel (our index 0), or the grey value.
MaskImage InstanceMask(const Image<uint8_t>& mask, int id) {
  MaskImage out(mask.width, mask.height, 1, 0);
  for (size_t p = 0; p < out.data.size(); ++p) out.data[p] = mask.data[p * mask.channels] == id;
  return out;
}

// A predicted mask: first channel > 127.
MaskImage ThresholdMask(const Image<uint8_t>& pred) {
  MaskImage out(pred.width, pred.height, 1, 0);
  for (size_t p = 0; p < pred.PixelCount(); ++p) out.data[p] = pred.data[p * pred.channels] > 127;
  return out;
}

// One "inst_id cls_id [synset] model" line of _meta.txt: the object with its
// instance id and category, or nothing for a blank line or a distractor (cls_id 0).
std::optional<DatasetObject> ParseMetaLine(const std::string& line, const std::string& where) {
  std::istringstream ls(line);
  std::vector<std::string> tokens;
  for (std::string t; ls >> t;) tokens.push_back(t);
  if (tokens.empty()) return std::nullopt;
  if (tokens.size() < 3 || tokens.size() > 4)
    ThrowInputError("{}: expected \"inst_id cls_id [synset] model\"", where);
  DatasetObject o;
  o.instance_id = ParseIndex(tokens[0], where + ": inst_id");
  const int cls_id = ParseIndex(tokens[1], where + ": cls_id");
  if (cls_id == 0) return std::nullopt;  // distractor
  if (cls_id > 6) ThrowInputError("{}: cls_id {} not in 0-6", where, cls_id);
  if (o.instance_id < 1 || o.instance_id > kMaxInstanceId)
    ThrowInputError("{}: inst_id {} not in 1-{} (mask values; 255 is background)", where,
                    o.instance_id, kMaxInstanceId);
  o.category = CategoryFromId(cls_id - 1);
  return o;
}

}  // namespace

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
      if (name.size() == 13 && name.substr(4) == "_meta.txt")
        images_.emplace_back(folder.path().filename().string(), MetaImageId(file.path()));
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
  const std::string gt_path = stem + "_gt.json";
  const json gt = ReadGtJson(gt_path, &frame);
  // Every image must have the camera's size (from _gt.json, else the options').
  frame.depth = ReadDepth(stem + "_depth.png", frame.camera);
  const Image<uint8_t> mask = ReadPng8(stem + "_mask.png", frame.camera, 0);
  if (options_.load_coord)
    out.coord = DecodeNocsCoord(ReadPng8(stem + "_coord.png", frame.camera, 3));
  std::istringstream meta(ReadFile(stem + "_meta.txt"));
  std::string line;
  for (int line_no = 1; std::getline(meta, line); ++line_no) {
    std::optional<DatasetObject> o =
        ParseMetaLine(line, fmt::format("{}_meta.txt:{}", stem, line_no));
    if (!o) continue;
    o->mask_visib = InstanceMask(mask, o->instance_id);
    const std::string pred_path = fmt::format("{}_pred_{}.png", stem, o->instance_id);
    if (fs::exists(pred_path)) o->mask_pred = ThresholdMask(ReadPng8(pred_path, frame.camera, 0));
    if (gt.is_object()) ApplyGroundTruth(gt, gt_path, &*o);
    frame.objects.push_back(std::move(*o));
  }
  return out;
}

}  // namespace rbpsim::dataset
