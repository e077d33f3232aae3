#pragma once
// Frame synthesis: sample a scene, place it in the ray-caster, search the
// occluder, render, degrade depth with the sensor model and masks with the
// segmentation model. The result (Observation) feeds the dataset writers and,
// through ExtractSamples, the estimators (core::ObjectSample).
//
// Determinism: Synthesize(k) depends only on the suite and k (all randomness
// from Rng::Derive(seed, {k, ...}); the renderer is bit-identical across
// thread counts), so frame k is the same whatever shard or thread does it.

#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/object_sample.h"
#include "renderer/frame.h"
#include "renderer/render_scene.h"
#include "scene/occluder_search.h"
#include "scene/sampler.h"
#include "scene/segmentation.h"
#include "scene/suite.h"

namespace rbpsim::scene {

/// Ground truth of one object in one frame.
struct ObjectTruth {
  int instance_id = 0;  ///< 1-based (instance map, NOCS mask value, BOP gt index + 1)
  Category category = Category::kBottle;
  Box9D box;           ///< camera_from_object (NOCS frame) and metric size, metres
  double scale = 1.0;  ///< metric bbox diagonal (m): p_in_camera = R (scale p_nocs_centred) + t
  renderer::ObjectStats stats;  ///< px counts, visib_fract, bboxes (exact render)
  int64_t px_count_valid = 0;   ///< visible pixels with a sensor depth value (BOP)
  bool handle_visible = true;   ///< mugs: is the handle visible (> 10 % of its pixels)
  std::string model_name;       ///< e.g. "mug_train_f000012_o3", unique per instance
};

struct Observation {
  int frame = 0;
  Camera camera;
  CellSpec cell;
  SampledScene scene;               ///< the sampled objects (shapes, world poses)
  renderer::Frame render;           ///< exact render: depth, ids, NOCS, normals, incidence, stats
  DepthImage depth;                 ///< sensor depth: {H,W} float32 z metres, 0 = no measurement
  std::vector<DetectedMask> masks;  ///< detector masks, one per object, in `objects` order
  std::vector<ObjectTruth> objects;
  std::optional<OccluderInfo> occluder;
};

class FrameSynthesizer {
 public:
  /// Imports the suite's user meshes once (InputError when one cannot be read).
  explicit FrameSynthesizer(Suite suite);
  const Suite& suite() const { return suite_; }
  int NumFrames() const { return suite_.NumFrames(); }
  /// Frame k (0 <= k < NumFrames()). Thread-safe: each call builds its own scene.
  Observation Synthesize(int frame) const;

 private:
  Suite suite_;
  std::vector<shapes::ShapeInstance> imported_;  ///< objects.meshes, NOCS frame
};

struct SampleOptions {
  bool use_detected_masks = true;  ///< false: the exact visible masks
  int min_points = 1;  ///< fewer observed points: no sample (missed detections give none)
};

/// An object's sample without observation: frame, instance, category, ground
/// truth, handle visibility and the cell's factors plus "visib_fract" (rounded to
/// 3 decimals, the records' factor key). ExtractSamples adds the points; the
/// eval loop records undetected objects with it.
ObjectSample SampleFromTruth(const Observation& observation, const ObjectTruth& truth);

/// Per detected object: mask ∩ valid sensor depth, back-projected to camera-frame
/// points (row-major pixel order), with ground truth, per-point NOCS
/// (R^T (p - t) / scale + 0.5 of each observed point: outside [0,1]^3 where the
/// mask bled onto something else), handle visibility and the cell's factors
/// plus "visib_fract".
std::vector<ObjectSample> ExtractSamples(const Observation& observation,
                                         const SampleOptions& options = {});

}  // namespace rbpsim::scene
