#include "scene/synthesis.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "renderer/raycaster.h"
#include "shapes/shape_instance.h"

namespace rbpsim::scene {
namespace {

std::string Shortest(double x) { return fmt::format("{}", x); }

int64_t CountLabel(const LabelImage& labels, int id) {
  int64_t n = 0;
  for (uint16_t l : labels.data) n += l == id;
  return n;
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

// Searches an occluder placement so that the target's visib_fract lands in
// the cell's range: the occluder stands on the table between the target and
// the camera, tall enough to hide it, and slides sideways; visib_fract grows
// with the sideways offset, so bisection on the offset finds the range.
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
    if (s.px_count_all >= 300 && s.visib_fract >= spec.visib_fract.lo) candidates.push_back(i);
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
  double width = 2 * r * rng.Uniform(0.9, 1.3);
  const double depth = rng.Uniform(0.02, 0.05);
  const double gap = rng.Uniform(0.01, 0.04);
  const double dist = r + 0.5 * depth + gap;
  // Height that hides the target's top from the eye at distance `dist` in front.
  double full = height + dist * (eye.y() - height) / std::max(ground, 1e-3);
  full *= rng.Uniform(1.0, 1.2);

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
  OccluderInfo best;
  double best_miss = 1e9;
  const double mid = spec.visib_fract.Mid();
  auto evaluate = [&](const OccluderCandidate& o) {
    render_scene.supports.push_back(ToPrimitive(o, spec.shape, scene.camera_from_world));
    const renderer::Frame f = raycaster.Render(render_scene, camera, labels_only);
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
  const double reach = r + 0.5 * width + 0.05;  // beyond this the occluder no longer covers
  int tries = spec.max_tries;
  // Grow until the centred occluder hides enough.
  double v0 = evaluate(candidate(0.0));
  while (--tries > 0 && v0 > spec.visib_fract.hi && width < 8 * r) {
    width *= 1.35;
    full *= 1.2;
    v0 = evaluate(candidate(0.0));
  }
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

}  // namespace

FrameSynthesizer::FrameSynthesizer(Suite suite) : suite_(std::move(suite)) {
  suite_.camera.Check();
  imported_ = ImportMeshes(suite_);
}

Observation FrameSynthesizer::Synthesize(int frame) const {
  Observation obs;
  obs.frame = frame;
  obs.camera = suite_.camera;
  obs.scene = SampleScene(suite_, frame, imported_.empty() ? nullptr : &imported_);
  obs.cell = obs.scene.cell;
  const Camera& camera = obs.camera;

  renderer::Raycaster raycaster;
  renderer::RenderScene render_scene;
  for (const SceneObject& o : obs.scene.objects) {
    std::vector<uint16_t> parts(o.shape.face_part.begin(), o.shape.face_part.end());
    const renderer::MeshId mesh = raycaster.AddMesh(o.shape.mesh, parts);
    renderer::ObjectInstance instance;
    instance.mesh = mesh;
    instance.camera_from_object = obs.scene.CameraFromObject(o);
    instance.scale = o.shape.scale;
    instance.instance_id = static_cast<uint16_t>(o.instance_id);
    instance.category_id = static_cast<uint16_t>(CategoryId(o.shape.category) + 1);
    render_scene.objects.push_back(instance);
  }
  render_scene.supports.push_back(renderer::SupportPrimitive::Plane(
      obs.scene.camera_from_world, suite_.table.size_x_m, suite_.table.size_z_m));
  if (suite_.table.background) {
    const double tan_x = std::max(camera.cx, camera.width - camera.cx) / camera.fx;
    const double tan_y = std::max(camera.cy, camera.height - camera.cy) / camera.fy;
    const double z = obs.scene.camera_from_world.t.norm() + 2.0;
    render_scene.supports.push_back(renderer::SupportPrimitive::Background(z, tan_x, tan_y));
  }

  Rng occluder_rng = Rng::Derive(suite_.seed, {static_cast<uint64_t>(frame), kOccluderStream});
  const OccluderSpec& occ = obs.cell.occluders;
  if (!obs.scene.objects.empty() && occ.probability > 0 &&
      occluder_rng.Bernoulli(occ.probability)) {
    obs.occluder = SearchOccluder(raycaster, render_scene, obs.scene, camera, occ, occluder_rng);
    if (obs.occluder) {
      render_scene.supports.push_back(obs.occluder->primitive);
      if (!obs.occluder->in_range)
        spdlog::debug("frame {}: occluder search ended at visib_fract {:.3f} outside [{}, {}]",
                      frame, obs.occluder->target_visib_fract, occ.visib_fract.lo,
                      occ.visib_fract.hi);
    }
  }

  obs.render = raycaster.Render(render_scene, camera);
  obs.depth = obs.render.depth;
  const SensorContext context{camera, &obs.render.incidence, obs.cell.noise_level,
                              &obs.render.depth};
  suite_.sensor.model.Apply(context, suite_.seed, static_cast<uint64_t>(frame), &obs.depth);

  std::vector<int> ids;
  for (const SceneObject& o : obs.scene.objects) ids.push_back(o.instance_id);
  const SegmentationModel segmentation(suite_.segmentation.options);
  obs.masks = segmentation.Apply(obs.render.instance_ids, obs.render.depth, ids,
                                 obs.cell.mask_level, suite_.seed, static_cast<uint64_t>(frame));

  for (size_t i = 0; i < obs.scene.objects.size(); ++i) {
    const SceneObject& o = obs.scene.objects[i];
    ObjectTruth t;
    t.instance_id = o.instance_id;
    t.category = o.shape.category;
    t.box.camera_from_object = obs.scene.CameraFromObject(o);
    t.box.size = o.shape.size;
    t.scale = o.shape.scale;
    t.stats = obs.render.objects[i];
    for (size_t p = 0; p < obs.depth.data.size(); ++p) {
      t.px_count_valid += obs.render.instance_ids.data[p] == o.instance_id && obs.depth.data[p] > 0;
    }
    if (t.category == Category::kMug) {
      const auto& all = t.stats.part_px_all;
      const auto& vis = t.stats.part_px_visib;
      const size_t handle = shapes::kPartHandle;
      t.handle_visible = all.size() > handle && vis.size() > handle && all[handle] > 0 &&
                         vis[handle] > 0.1 * all[handle];
    }
    t.model_name = fmt::format("{}_{}_f{:06d}_o{}", CategoryName(t.category), obs.cell.family,
                               frame, o.instance_id);
    obs.objects.push_back(std::move(t));
  }
  return obs;
}

ObjectSample SampleFromTruth(const Observation& obs, const ObjectTruth& t) {
  ObjectSample s;
  s.frame = obs.frame;
  s.instance = t.instance_id;
  s.category = t.category;
  s.gt = t.box;
  s.handle_visible = t.handle_visible;
  s.factors = obs.cell.factors;
  s.factors["visib_fract"] = Shortest(std::round(t.stats.visib_fract * 1000) / 1000);
  return s;
}

std::vector<ObjectSample> ExtractSamples(const Observation& obs, const SampleOptions& options) {
  std::vector<ObjectSample> out;
  const Camera& camera = obs.camera;
  for (size_t i = 0; i < obs.objects.size(); ++i) {
    const ObjectTruth& t = obs.objects[i];
    const DetectedMask& mask = obs.masks[i];
    if (options.use_detected_masks && !mask.detected) continue;
    std::vector<int> pixels;
    for (int v = 0; v < camera.height; ++v) {
      for (int u = 0; u < camera.width; ++u) {
        const size_t p = static_cast<size_t>(v) * camera.width + u;
        const bool in = options.use_detected_masks
                            ? mask.mask.data[p] != 0
                            : obs.render.instance_ids.data[p] == t.instance_id;
        if (in && obs.depth.data[p] > 0) pixels.push_back(static_cast<int>(p));
      }
    }
    if (static_cast<int>(pixels.size()) < std::max(1, options.min_points)) continue;
    ObjectSample s = SampleFromTruth(obs, t);
    s.points.resize(static_cast<Eigen::Index>(pixels.size()), 3);
    s.nocs.resize(static_cast<Eigen::Index>(pixels.size()), 3);
    const Pose object_from_camera = t.box.camera_from_object.Inverse();
    for (size_t k = 0; k < pixels.size(); ++k) {
      const int u = pixels[k] % camera.width, v = pixels[k] / camera.width;
      const Vec3d p = camera.Backproject(u, v, obs.depth.data[pixels[k]]);
      s.points.row(k) = p.cast<float>().transpose();
      s.nocs.row(k) =
          (object_from_camera * p / t.scale + Vec3d::Constant(0.5)).cast<float>().transpose();
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace rbpsim::scene
