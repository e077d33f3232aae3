#pragma once
// The occluder search: one box or cylinder stood on the table between the
// camera and a target object, placed so that the target's visib_fract lands
// in the cell's range (OccluderSpec). FrameSynthesizer calls it before the
// frame's full render; each try is a labels-only render.

#include <optional>

#include "core/camera.h"
#include "core/rng.h"
#include "renderer/raycaster.h"
#include "renderer/render_scene.h"
#include "scene/sampler.h"
#include "scene/suite.h"

namespace rbpsim::scene {

/// The occluder of a frame, when it has one.
struct OccluderInfo {
  renderer::SupportPrimitive primitive;  ///< camera frame
  int target_instance = 0;
  double target_visib_fract = 1.0;  ///< achieved
  bool in_range = false;            ///< achieved visib_fract within the cell's target range
  int renders = 0;                  ///< renders the search spent
};

/// Picks a target among the objects of `render_scene` (which holds `scene`'s
/// objects and supports, and is the same on return) visible enough and large
/// enough to measure, sizes an occluder in front of it and slides it sideways
/// (bisection on the offset) until the target's visib_fract lies in
/// spec.visib_fract, in at most spec.max_tries renders. Returns the best
/// placement found (in_range says whether it hit the range), or nullopt when
/// no object qualifies as a target. Draws from `rng` in a fixed order.
std::optional<OccluderInfo> SearchOccluder(const renderer::Raycaster& raycaster,
                                           renderer::RenderScene& render_scene,
                                           const SampledScene& scene, const Camera& camera,
                                           const OccluderSpec& spec, Rng& rng);

}  // namespace rbpsim::scene
