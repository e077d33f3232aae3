#include "scene/occluder_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

namespace rbpsim::scene {
namespace {

// The search's tuning. None of these is a suite key: a suite says what
// occlusion it wants (OccluderSpec), these say how the search gets there.
// Changing one changes every occluded frame (and the frame digests).

// A target needs this many amodal pixels: visib_fract is aimed at as a pixel
// ratio, and with fewer pixels one pixel moves it by more than 1/300.
constexpr int64_t kMinTargetPixels = 300;
// Occluder width per target diameter (2 * footprint radius): about as wide as
// the target, so that centred it hides it and slid sideways it uncovers it
// gradually; the jitter keeps occluders of the same target apart.
constexpr Range kWidthPerDiameter{0.9, 1.3};
// Box thickness along the line of sight, metres: a board or a book, thin
// enough not to reach other objects (a cylinder's depth is its width).
constexpr Range kBoxDepthM{0.02, 0.05};
// Clearance between the target's footprint circle and the occluder's near
// face, metres, so that the two never interpenetrate.
constexpr Range kGapM{0.01, 0.04};
// Factor on the height that just hides the target's top from the eye: some
// margin over the silhouette (the top is not all at the footprint centre),
// and varied heights.
constexpr Range kHeightMargin{1.0, 1.2};
// Horizontal eye-to-target distance floor, metres: a camera straight above
// the target would divide the height formula by zero.
constexpr double kMinGroundDistM = 1e-3;
// Growth while the centred occluder still leaves the target too visible
// (a tall target, a camera looking over the occluder): per render, width
// x1.35 and height x1.2, up to a width of 8 footprint radii (4 diameters,
// beyond which the occluder is a wall). From the initial 1.8-2.6 radii that
// is at most 5 renders, leaving most of max_tries (24 by default) to the
// bisection.
constexpr double kWidthGrowth = 1.35;
constexpr double kHeightGrowth = 1.2;
constexpr double kMaxWidthPerRadius = 8.0;
// Sideways offset at which the occluder's edge clears the target's footprint
// (r + width / 2), plus this margin, metres, for the perspective: the
// occluder stands nearer the camera, so it covers a wider angle than at the
// target.
constexpr double kReachMarginM = 0.05;

int64_t CountLabel(const LabelImage& labels, int id) {
  int64_t n = 0;
  for (uint16_t l : labels.data) n += l == id;
  return n;
}

// x - k exactly, or nothing (Knuth's TwoSum error term is zero iff the
// rounded difference is exact).
std::optional<double> ExactMinus(double x, int k) {
  const double b = -static_cast<double>(k);
  const double s = x + b;
  const double bp = s - x;
  const double err = (x - (s - bp)) + (b - bp);
  if (err != 0) return std::nullopt;
  return s;
}

// Adding an occluder only hides pixels, so the target's pixels in a render
// with one lie in its visible box of the render without: each candidate
// render covers that box alone (~1/10 of the frame). The cropped camera casts
// the full camera's rays there (RayGen's (u - cx) / fx, with u and cx moved
// by the same whole number of pixels, exactly); without an exact shift, or
// with nothing visible, the full camera.
Camera CropTo(const Camera& camera, const renderer::PixelBox& box) {
  if (box.empty()) return camera;
  const std::optional<double> cx = ExactMinus(camera.cx, box.x);
  const std::optional<double> cy = ExactMinus(camera.cy, box.y);
  if (!cx || !cy) return camera;
  Camera crop = camera;
  crop.cx = *cx;
  crop.cy = *cy;
  crop.width = box.w;
  crop.height = box.h;
  return crop;
}

struct OccluderCandidate {
  Vec3d centre;  // world, on the table
  Mat3d R;       // world_from_occluder
  Vec3d size;    // box extents (cylinder: diameter, height, diameter)
};

renderer::SupportPrimitive ToPrimitive(const OccluderCandidate& c, const std::string& shape,
                                       const Pose& camera_from_world) {
  const Pose camera_from_occluder = camera_from_world * Pose{c.R, c.centre};
  if (shape == "cylinder") {
    return renderer::SupportPrimitive::Cylinder(camera_from_occluder, 0.5 * c.size.x(), c.size.y());
  }
  return renderer::SupportPrimitive::Box(camera_from_occluder, c.size);
}

}  // namespace

// The occluder stands on the table between the target and the camera, tall
// enough to hide it, and slides sideways; visib_fract grows with the
// sideways offset, so bisection on the offset finds the range.
std::optional<OccluderInfo> SearchOccluder(const renderer::Raycaster& raycaster,
                                           renderer::RenderScene& render_scene,
                                           const SampledScene& scene, const Camera& camera,
                                           const OccluderSpec& spec, Rng& rng) {
  renderer::RenderOptions stats_options;
  stats_options.nocs = false;
  stats_options.normals = false;
  stats_options.amodal_masks = false;
  const renderer::Frame base = raycaster.Render(render_scene, camera, stats_options);
  // Candidates: visible enough before the occluder, and large enough to measure.
  std::vector<int> candidates;
  for (size_t i = 0; i < base.objects.size(); ++i) {
    const auto& s = base.objects[i];
    if (s.px_count_all >= kMinTargetPixels && s.visib_fract >= spec.visib_fract.lo) {
      candidates.push_back(i);
    }
  }
  if (candidates.empty()) return std::nullopt;
  const int index = candidates[rng.UniformInt(0, static_cast<int64_t>(candidates.size()) - 1)];
  const SceneObject& target = scene.objects[index];
  const int64_t px_all = base.objects[index].px_count_all;
  const int id = target.instance_id;

  const Pose world_from_camera = scene.camera_from_world.Inverse();
  const Vec3d eye = world_from_camera.t;
  const Vec3d c = target.world_from_object.t;
  Vec3d dir(eye.x() - c.x(), 0, eye.z() - c.z());
  const double ground = dir.norm();
  dir /= ground;
  const Vec3d perp(-dir.z(), 0, dir.x());
  const double side = rng.Bernoulli(0.5) ? 1.0 : -1.0;
  const double r = target.footprint_radius_m;
  const double height = target.shape.size.y();
  double width = 2 * r * rng.Uniform(kWidthPerDiameter.lo, kWidthPerDiameter.hi);
  const double depth = rng.Uniform(kBoxDepthM.lo, kBoxDepthM.hi);
  const double gap = rng.Uniform(kGapM.lo, kGapM.hi);
  const double dist = r + 0.5 * depth + gap;
  // Height that hides the target's top from the eye at distance `dist` in
  // front (similar triangles from the eye over the occluder's top).
  double full = height + dist * (eye.y() - height) / std::max(ground, kMinGroundDistM);
  full *= rng.Uniform(kHeightMargin.lo, kHeightMargin.hi);

  Mat3d R;
  R.col(0) = perp;
  R.col(1) = Vec3d::UnitY();
  R.col(2) = -dir;
  auto candidate = [&](double offset) {
    OccluderCandidate o;
    o.size = Vec3d(width, full, spec.shape == "cylinder" ? width : depth);
    o.centre = c + dist * dir + side * offset * perp;
    o.centre.y() = 0.5 * full;
    o.R = R;
    return o;
  };
  renderer::RenderOptions labels_only = renderer::RenderOptions::DepthOnly();
  labels_only.labels = true;
  const Camera target_view = CropTo(camera, base.objects[index].bbox_visib);
  OccluderInfo best;
  double best_miss = std::numeric_limits<double>::infinity();  // none yet
  const double mid = spec.visib_fract.Mid();
  // Renders with candidate o, keeps it when it is the best so far (in range,
  // else nearest the range's middle) and returns the target's visib_fract.
  auto evaluate = [&](const OccluderCandidate& o) {
    render_scene.supports.push_back(ToPrimitive(o, spec.shape, scene.camera_from_world));
    const renderer::Frame f = raycaster.Render(render_scene, target_view, labels_only);
    render_scene.supports.pop_back();
    const double visib = static_cast<double>(CountLabel(f.instance_ids, id)) / px_all;
    ++best.renders;
    const double miss = spec.visib_fract.Contains(visib) ? -1.0 : std::fabs(visib - mid);
    if (miss < best_miss) {
      best_miss = miss;
      best.primitive = ToPrimitive(o, spec.shape, scene.camera_from_world);
      best.target_visib_fract = visib;
      best.in_range = spec.visib_fract.Contains(visib);
    }
    return visib;
  };
  // Beyond this offset the occluder no longer covers the target.
  const double reach = r + 0.5 * width + kReachMarginM;
  int tries = spec.max_tries;
  // Grow until the centred occluder hides enough.
  double v0 = evaluate(candidate(0.0));
  while (--tries > 0 && v0 > spec.visib_fract.hi && width < kMaxWidthPerRadius * r) {
    width *= kWidthGrowth;
    full *= kHeightGrowth;
    v0 = evaluate(candidate(0.0));
  }
  // Bisection on the offset: visib_fract grows as the occluder slides away.
  if (!best.in_range) {
    double lo = 0.0, hi = reach + 0.5 * width;
    while (tries-- > 0 && !best.in_range) {
      const double offset = 0.5 * (lo + hi);
      const double v = evaluate(candidate(offset));
      if (v < spec.visib_fract.lo) {
        lo = offset;
      } else {
        hi = offset;
      }
    }
  }
  best.target_instance = id;
  return best;
}

}  // namespace rbpsim::scene
