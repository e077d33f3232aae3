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

namespace rbpsim::renderer {
class Raycaster;
}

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

/// Where one Synthesize call spent its CPU time, process CPU ms per stage:
/// meaningful when the frame is made alone on one thread (`rbpsim bench`).
struct SynthesisProfile {
  double sample_ms = 0;    ///< SampleScene: cell, shapes (generation, deformation), poses
  double place_ms = 0;     ///< meshes into the ray-caster (BVH builds), supports
  double occluder_ms = 0;  ///< the occluder search (its renders)
  double render_ms = 0;    ///< the main render, all outputs
  double sensor_ms = 0;    ///< the depth-sensor model
  std::vector<double> sensor_stage_ms;  ///< per stage of the sensor model (its order)
  double detector_ms = 0;               ///< the segmentation-error model
  double truth_ms = 0;                  ///< per-object ground truth
  double Total() const {
    return sample_ms + place_ms + occluder_ms + render_ms + sensor_ms + detector_ms + truth_ms;
  }
};

class FrameSynthesizer {
 public:
  /// Imports the suite's user meshes once (InputError when one cannot be read).
  explicit FrameSynthesizer(Suite suite);
  const Suite& suite() const { return suite_; }
  int NumFrames() const { return suite_.NumFrames(); }
  /// Frame k (0 <= k < NumFrames()). Thread-safe: each call builds its own scene.
  /// `profile`, when given, receives the CPU time of each stage.
  Observation Synthesize(int frame, SynthesisProfile* profile = nullptr) const;
  /// The ray-caster scene of a sampled frame without its occluder: the
  /// objects' meshes stored in `raycaster`, the table and the background.
  renderer::RenderScene PlaceScene(const SampledScene& scene, renderer::Raycaster* raycaster) const;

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
