#pragma once
// BOP "scenewise" writer (bop_toolkit docs/bop_datasets_format.md; field names
// and units in shared/design/formats_and_sensors.md §2):
//
//   ROOT/camera.json                       cx, cy, depth_scale, fx, fy, height, width
//   ROOT/models/models_info.json           per obj_id: diameter, min_*, size_* (mm), symmetries_*
//   ROOT/models/obj_OBJID.ply              the instance mesh, mm, object (NOCS) frame
//   ROOT/<split>/<scene 06d>/scene_camera.json   cam_K, depth_scale, cam_R_w2c, cam_t_w2c (mm)
//                            scene_gt.json       obj_id, cam_R_m2c (row-major), cam_t_m2c (mm)
//                            scene_gt_info.json  bbox_obj, bbox_visib, px_count_all,
//                                                px_count_valid, px_count_visib, visib_fract
//                            scene_gt_rbpsim.json  extras: category, size/scale (m),
//                                                handle_visible, factors, frame, detected
//                            depth/IMID.png      uint16, depth · depth_scale = mm, clipped
//                            mask/IMID_GTID.png  amodal silhouette in the image, 0/255
//                            mask_visib/IMID_GTID.png  visible mask, 0/255
//                            mask_pred/IMID_GTID.png   detector mask (absent = missed)
//
// Mapping: one BOP scene per sweep cell (scene_id = cell index), im_id = frame
// within the cell, GTID = object order (instance_id - 1). Every generated
// instance is its own rigid model: obj_id = 20 · frame + instance_id (frames
// hold < 20 objects), so obj_id is unique over the dataset.
//
// Writes are per frame and atomic: images first, then the frame's fragment
// <scene>/rbpsim_frames/IMID.json; a frame is finished iff its fragment
// exists, so a rerun skips finished frames and redoes half-written ones. The
// scene_*.json files (and models_info.json) are merged from the fragments,
// and only once every expected frame is there, so concurrent shards can only
// ever write the same, complete content.

#include <filesystem>
#include <string>

#include "core/camera.h"
#include "dataset/frame_pngs.h"
#include "scene/synthesis.h"

namespace rbpsim::dataset {

namespace fs = std::filesystem;

struct BopWriterOptions {
  std::string split = "test";
  int png_level = 1;         ///< zlib level 0-9
  double depth_scale = 1.0;  ///< mm per depth-PNG unit (BOP depth_scale)
  bool write_models = true;  ///< models/obj_*.ply (one per instance)
  bool write_pred_masks = true;
  void Check() const;
};

/// BOP obj_id of instance `instance_id` (1-based) in global frame `frame`.
int BopObjId(int frame, int instance_id);

class BopWriter {
 public:
  BopWriter(fs::path root, const Camera& camera, const BopWriterOptions& options = {});

  /// camera.json (atomic; identical content on every call).
  void WriteCamera() const;
  bool FrameDone(int scene_id, int im_id) const;
  /// All files of one frame; the fragment last.
  /// `pngs`, when given, holds `obs`'s PNGs shared with the NOCS writer.
  void WriteFrame(const scene::Observation& obs, int scene_id, int im_id,
                  FramePngs* pngs = nullptr) const;
  /// Merges scene_*.json when frames 0..expected_frames-1 are all done. Returns true if written.
  bool FinalizeScene(int scene_id, int expected_frames) const;
  /// Merges models/models_info.json over the given scenes when all are complete.
  bool FinalizeModels(const std::vector<std::pair<int, int>>& scene_frame_counts) const;

  fs::path SceneDir(int scene_id) const;

 private:
  fs::path root_;
  Camera camera_;
  BopWriterOptions options_;
};

}  // namespace rbpsim::dataset
