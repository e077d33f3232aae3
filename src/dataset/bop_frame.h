#pragma once
// What the dataset readers (BOP and NOCS layouts) hand back for one image:
// intrinsics, metric depth and, per ground-truth object, its masks and —
// when the files carry them — category, 9-DoF box and handle visibility.
// `rbpsim eval` turns these into core::ObjectSamples with ToObjectSamples.

#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/category.h"
#include "core/image.h"
#include "core/object_sample.h"
#include "core/pose.h"

namespace rbpsim::dataset {

struct DatasetObject {
  int instance_id = 0;  ///< 1-based within the image (BOP: gt index + 1; NOCS: inst_id)
  int obj_id = 0;       ///< BOP obj_id (NOCS: 0)
  std::optional<Category> category;  ///< unknown for BOP datasets without rbpsim extras
  std::optional<Box9D> gt;           ///< camera_from_object (metres) and metric size, when known
  double scale = 0.0;                ///< metric bbox diagonal (m), 0 when unknown
  bool handle_visible = true;
  double visib_fract = -1.0;  ///< -1 when the dataset does not say
  MaskImage mask_visib;       ///< {H,W} 0/1 visible mask (may be empty)
  MaskImage mask_pred;        ///< {H,W} 0/1 detector mask; empty = not detected / not given
  std::map<std::string, std::string> factors;  ///< rbpsim extras (sweep factors)
};

struct DatasetFrame {
  std::string scene;  ///< BOP scene folder "000003" / NOCS folder "00003"
  int image_id = 0;
  int frame = -1;  ///< rbpsim global frame index when known, else -1
  Camera camera;
  DepthImage depth;  ///< {H,W} float32 z metres, 0 = missing
  std::vector<DatasetObject> objects;
};

/// Masked, valid depth back-projected per object (use_pred_masks: the detector
/// masks when present, objects without one are skipped; else mask_visib).
std::vector<ObjectSample> ToObjectSamples(const DatasetFrame& frame, bool use_pred_masks,
                                          int min_points = 1);

}  // namespace rbpsim::dataset
