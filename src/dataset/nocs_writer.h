#pragma once
// NOCS-layout writer (hughw19/NOCS_CVPR2019 dataset.py; object-deformnet
// preprocess; formats_and_sensors.md §2), one folder per sweep cell:
//
//   ROOT/<split>/<cell 05d>/<im 04d>_depth.png   uint16 mm, 1 channel (REAL275 style)
//                           <im>_mask.png        uint8 instance id (1-based), 255 = background
//                           <im>_coord.png       uint8 RGB: (x, y, 1 - z) · 255 of the NOCS
//                                                coordinate, so the loader's BGR->RGB, /255,
//                                                z = 1 - z gives it back; 0 off objects
//                           <im>_meta.txt        "inst_id cls_id model_name" per line (cls_id 1-6)
//                           <im>_gt.json         K, per object: inst_id, cls_id, category,
//                                                rotation (row-major), translation (m), size (m),
//                                                scale (m), handle_visibility, visib_fract,
//                                                bbox [y1, x1, y2, x2], detected, factors
//                           <im>_pred_<inst>.png detector mask 0/255 (absent = missed)
//                           <im>_depth.exr (Z), <im>_coord.exr (R, G, B)   float32, with write_exr
//                           (image_io.h)
//
// Per-frame atomic writes; the gt JSON goes last and marks the frame finished.

#include <filesystem>
#include <string>

#include "dataset/frame_pngs.h"
#include "scene/synthesis.h"

namespace rbpsim::dataset {

namespace fs = std::filesystem;

struct NocsWriterOptions {
  std::string split = "test";
  int png_level = 1;
  bool write_exr = false;
  bool write_pred_masks = true;
  void Check() const;
};

class NocsWriter {
 public:
  NocsWriter(fs::path root, const NocsWriterOptions& options = {});
  fs::path FrameStem(int folder, int im_id) const;  ///< ROOT/split/FFFFF/IIII
  bool FrameDone(int folder, int im_id) const;
  /// `pngs`, when given, holds `obs`'s PNGs shared with the BOP writer.
  void WriteFrame(const scene::Observation& obs, int folder, int im_id,
                  FramePngs* pngs = nullptr) const;

 private:
  fs::path root_;
  NocsWriterOptions options_;
};

/// The NOCS coord encoding: round(255 · (x, y, 1 - z)) in file channel order R, G, B.
Image<uint8_t> EncodeNocsCoord(const Image<float>& nocs, const LabelImage& instance_ids);
/// Its decoding (as the NOCS loader does): /255, z = 1 - z; zero where all channels are 0.
Image<float> DecodeNocsCoord(const Image<uint8_t>& rgb);

}  // namespace rbpsim::dataset
