#pragma once
// BOP scenewise reader, for datasets this tool or another one wrote
// (bop_toolkit layout, formats_and_sensors.md §2). Depth comes back in metres
// (PNG · depth_scale = mm); scene_gt poses become Box9D in the NOCS sense:
// the model's bbox centre (from models_info min_*/size_*) becomes the box
// origin, size = size_* in metres. rbpsim's scene_gt_rbpsim.json, when
// present, adds category, metric size, handle visibility and factors; for
// foreign datasets BopReaderOptions::categories maps obj_id -> category.

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "dataset/bop_frame.h"

namespace rbpsim::dataset {

namespace fs = std::filesystem;

struct BopReaderOptions {
  std::string split = "test";
  std::map<int, Category> categories;  ///< obj_id -> category for foreign datasets
  bool load_masks = true;              ///< mask_visib/ and mask_pred/
};

class BopReader {
 public:
  /// Throws InputError when root/<split> is missing.
  explicit BopReader(fs::path root, BopReaderOptions options = {});
  /// (scene folder, im_id), sorted.
  const std::vector<std::pair<std::string, int>>& Images() const { return images_; }
  /// Throws InputError naming the file when something is missing or malformed.
  DatasetFrame Read(const std::string& scene, int im_id) const;

 private:
  fs::path root_;
  BopReaderOptions options_;
  std::vector<std::pair<std::string, int>> images_;
};

}  // namespace rbpsim::dataset
