#include "scene/synthesis.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "core/cpu_time.h"
#include "core/error.h"
#include "core/rng.h"
#include "renderer/raycaster.h"
#include "shapes/shape_instance.h"

namespace rbpsim::scene {
namespace {

std::string Shortest(double x) { return fmt::format("{}", x); }

}  // namespace

FrameSynthesizer::FrameSynthesizer(Suite suite) : suite_(std::move(suite)) {
  suite_.camera.Check();
  imported_ = ImportMeshes(suite_);
}

renderer::RenderScene FrameSynthesizer::PlaceScene(const SampledScene& scene,
                                                   renderer::Raycaster* raycaster) const {
  const Camera& camera = suite_.camera;
  renderer::RenderScene render_scene;
  for (const SceneObject& o : scene.objects) {
    std::vector<uint16_t> parts(o.shape.face_part.begin(), o.shape.face_part.end());
    const renderer::MeshId mesh = raycaster->AddMesh(o.shape.mesh, parts);
    renderer::ObjectInstance instance;
    instance.mesh = mesh;
    instance.camera_from_object = scene.CameraFromObject(o);
    instance.scale = o.shape.scale;
    instance.instance_id = static_cast<uint16_t>(o.instance_id);
    instance.category_id = static_cast<uint16_t>(CategoryId(o.shape.category) + 1);
    render_scene.objects.push_back(instance);
  }
  render_scene.supports.push_back(renderer::SupportPrimitive::Plane(
      scene.camera_from_world, suite_.table.size_x_m, suite_.table.size_z_m));
  if (suite_.table.background) {
    const double tan_x = std::max(camera.cx, camera.width - camera.cx) / camera.fx;
    const double tan_y = std::max(camera.cy, camera.height - camera.cy) / camera.fy;
    const double z = scene.camera_from_world.t.norm() + 2.0;
    render_scene.supports.push_back(renderer::SupportPrimitive::Background(z, tan_x, tan_y));
  }
  return render_scene;
}

Observation FrameSynthesizer::Synthesize(int frame, SynthesisProfile* profile) const {
  // Adds the CPU time since the last lap to one stage of the profile.
  double lap = profile ? ProcessCpuMs() : 0.0;
  auto stage_done = [&](double SynthesisProfile::*stage) {
    if (!profile) return;
    const double now = ProcessCpuMs();
    profile->*stage += now - lap;
    lap = now;
  };
  Observation obs;
  obs.frame = frame;
  obs.camera = suite_.camera;
  obs.scene = SampleScene(suite_, frame, imported_.empty() ? nullptr : &imported_);
  obs.cell = obs.scene.cell;
  const Camera& camera = obs.camera;
  stage_done(&SynthesisProfile::sample_ms);

  renderer::Raycaster raycaster;
  renderer::RenderScene render_scene = PlaceScene(obs.scene, &raycaster);
  stage_done(&SynthesisProfile::place_ms);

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
  stage_done(&SynthesisProfile::occluder_ms);

  obs.render = raycaster.Render(render_scene, camera);
  stage_done(&SynthesisProfile::render_ms);
  obs.depth = obs.render.depth;
  const SensorContext context{camera, &obs.render.incidence, obs.cell.noise_level,
                              &obs.render.depth};
  suite_.sensor.model.Apply(context, suite_.seed, static_cast<uint64_t>(frame), &obs.depth,
                            profile ? &profile->sensor_stage_ms : nullptr);
  stage_done(&SynthesisProfile::sensor_ms);

  std::vector<int> ids;
  for (const SceneObject& o : obs.scene.objects) ids.push_back(o.instance_id);
  const SegmentationModel segmentation(suite_.segmentation.options);
  obs.masks = segmentation.Apply(obs.render.instance_ids, obs.render.depth, ids,
                                 obs.cell.mask_level, suite_.seed, static_cast<uint64_t>(frame));
  stage_done(&SynthesisProfile::detector_ms);

  // Visible pixels with a sensor depth value, per instance id, in one pass.
  int max_id = 0;
  for (const SceneObject& o : obs.scene.objects) max_id = std::max(max_id, o.instance_id);
  std::vector<int64_t> valid_px(static_cast<size_t>(max_id) + 1, 0);
  for (size_t p = 0; p < obs.depth.data.size(); ++p) {
    const uint16_t id = obs.render.instance_ids.data[p];
    if (id <= max_id) valid_px[id] += obs.depth.data[p] > 0;
  }
  for (size_t i = 0; i < obs.scene.objects.size(); ++i) {
    const SceneObject& o = obs.scene.objects[i];
    ObjectTruth t;
    t.instance_id = o.instance_id;
    t.category = o.shape.category;
    t.box.camera_from_object = obs.scene.CameraFromObject(o);
    t.box.size = o.shape.size;
    t.scale = o.shape.scale;
    t.stats = obs.render.objects[i];
    t.px_count_valid = valid_px[o.instance_id];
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
  stage_done(&SynthesisProfile::truth_ms);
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
