#pragma once
// NOCS-layout reader: this tool's output and the public CAMERA/Real layouts.
// Depth: uint16 mm (Real, ours) or CAMERA's 3-channel encoding (cv2 channels
// [1]·256 + [2], 32001 -> 0 as SPD does). Mask: cv2 channel [2] (or the single
// channel), 255 = background. Meta: "inst_id cls_id [synset] model" lines;
// cls_id 0 (distractor) is skipped. Ground truth (pose, size, handle
// visibility) comes from <im>_gt.json when present — public NOCS data keeps
// poses in SPD's _label.pkl instead, which is not read here.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "dataset/bop_frame.h"
#include "dataset/nocs_writer.h"

namespace rbpsim::dataset {

struct NocsReaderOptions {
  std::string split = "test";
  Camera camera = Camera::Real275();  ///< when a frame has no _gt.json with K
  bool load_coord = false;            ///< decode _coord.png into NocsFrame::coord
};

struct NocsFrame {
  DatasetFrame frame;
  Image<float> coord;  ///< {H,W,3} decoded NOCS map (load_coord), 0 off objects
};

class NocsReader {
 public:
  explicit NocsReader(fs::path root, NocsReaderOptions options = {});
  /// (folder, im_id) of every frame with a _meta.txt, sorted.
  const std::vector<std::pair<std::string, int>>& Images() const { return images_; }
  NocsFrame Read(const std::string& folder, int im_id) const;

 private:
  fs::path root_;
  NocsReaderOptions options_;
  std::vector<std::pair<std::string, int>> images_;
};

}  // namespace rbpsim::dataset
