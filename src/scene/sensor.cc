#include "scene/sensor.h"

#include <cmath>

#include "core/cpu_time.h"
#include "core/error.h"

namespace rbpsim::scene {

std::string SensorModel::Describe() const {
  if (stages_.empty()) return "ideal";
  std::string out;
  for (const auto& stage : stages_) {
    if (!out.empty()) out += "+";
    out += stage->Name();
  }
  return out;
}

void SensorModel::Apply(const SensorContext& context, uint64_t seed, uint64_t frame,
                        DepthImage* depth, std::vector<double>* stage_cpu_ms) const {
  RBPSIM_CHECK(depth != nullptr);
  RBPSIM_CHECK_EQ(depth->width, context.camera.width);
  RBPSIM_CHECK_EQ(depth->height, context.camera.height);
  RBPSIM_CHECK_EQ(depth->channels, 1);
  if (context.clean_depth) {
    RBPSIM_CHECK_EQ(context.clean_depth->width, depth->width);
    RBPSIM_CHECK_EQ(context.clean_depth->height, depth->height);
  }
  if (context.incidence) {
    RBPSIM_CHECK_EQ(context.incidence->width, depth->width);
    RBPSIM_CHECK_EQ(context.incidence->height, depth->height);
  }
  RBPSIM_CHECK_GE(context.level, 0.0);
  if (stage_cpu_ms) stage_cpu_ms->resize(stages_.size(), 0.0);
  for (size_t i = 0; i < stages_.size(); ++i) {
    const double start = stage_cpu_ms ? ProcessCpuMs() : 0.0;
    Rng rng = Rng::Derive(seed, {frame, kSensorStream, static_cast<uint64_t>(i)});
    stages_[i]->Apply(context, rng, depth);
    if (stage_cpu_ms) (*stage_cpu_ms)[i] += ProcessCpuMs() - start;
  }
}

int SamplePoisson(Rng& rng, double mean) {
  if (!(mean > 0)) return 0;
  // Knuth's product of uniforms; split large means so exp(-mean) stays representable.
  int count = 0;
  while (mean > 30.0) {
    count += SamplePoisson(rng, 30.0);
    mean -= 30.0;
  }
  const double limit = std::exp(-mean);
  double product = rng.Uniform();
  while (product > limit) {
    ++count;
    product *= rng.Uniform();
  }
  return count;
}

SensorModel MakeKinectV1Model(double range_min_m) {
  SensorModel model;
  model.Add(MakeShadow({}));
  model.Add(MakeEdgeDropout({}));
  model.Add(MakeKinectNoise({}));
  model.Add(MakeDisparityQuantization({}));
  IncidenceDropoutOptions incidence;
  // Cubic in (1 - cos theta): about 0 below 30 degrees, 1/8 at 60, 1/2 at 80, so
  // grazing surfaces (the far table) thin out while facing ones stay dense.
  incidence.scale = 1.0;
  incidence.power = 3.0;
  model.Add(MakeIncidenceDropout(incidence));
  model.Add(MakeRandomHoles({}));
  RangeClipOptions clip;
  clip.min_m = range_min_m;
  model.Add(MakeRangeClip(clip));
  model.Add(MakeQuantize({}));
  return model;
}

}  // namespace rbpsim::scene
