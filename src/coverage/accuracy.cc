#include "coverage/accuracy.h"

#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <regex>

#include "core/error.h"
#include "core/parallel.h"
#include "scene/sampler.h"

namespace rbpsim::coverage {

bool Passes(const eval::Record& record, const std::string& metric) {
  static const std::regex deg_cm(R"((\d+)deg(\d+)cm)"), iou(R"(IoU(\d+)(_true)?)");
  std::smatch m;
  bool pose = false, exact = false;
  double a = 0, b = 0;
  if (std::regex_match(metric, m, deg_cm)) {
    pose = true;
    a = std::stod(m[1]);
    b = std::stod(m[2]);
  } else if (std::regex_match(metric, m, iou)) {
    a = std::stod(m[1]) / 100.0;
    exact = m[2].matched;
  } else {
    ThrowInputError("--metric: \"{}\" is not XdegYcm or IoUNN[_true]", metric);
  }
  if (!record.has_prediction) return false;
  if (pose) return record.errors.rotation_deg <= a && record.errors.translation_cm <= b;
  return (exact ? record.errors.iou_true : record.errors.iou_legacy) >= a;
}

std::vector<ShapeSample> RecordShapes(const scene::Suite& suite,
                                      const std::vector<shapes::ShapeInstance>& imported,
                                      const std::vector<eval::Record>& records, uint64_t seed,
                                      const SamplingOptions& options) {
  // Records by frame, so each scene is sampled once.
  std::map<int, std::vector<size_t>> by_frame;
  for (size_t i = 0; i < records.size(); ++i) {
    if (records[i].frame < 0 || records[i].frame >= suite.NumFrames())
      ThrowInputError("accuracy: record {} has frame {}, not a frame of suite {}", i,
                      records[i].frame, suite.path);
    by_frame[records[i].frame].push_back(i);
  }
  std::vector<std::pair<int, std::vector<size_t>>> frames(by_frame.begin(), by_frame.end());
  std::vector<std::optional<ShapeSample>> out(records.size());
  constexpr double kDeg = M_PI / 180.0;
  ParallelFor(size_t{0}, frames.size(), [&](size_t f) {
    const scene::SampledScene scene = scene::SampleScene(suite, frames[f].first, &imported);
    for (const size_t i : frames[f].second) {
      const eval::Record& r = records[i];
      const scene::SceneObject* object = nullptr;
      for (const scene::SceneObject& o : scene.objects)
        if (o.instance_id == r.instance) object = &o;
      if (!object || object->shape.category != r.category)
        ThrowInputError("accuracy: record {} (frame {}, instance {}) is not an object of suite {}",
                        i, r.frame, r.instance, suite.path);
      const shapes::ShapeInstance& shape = object->shape;
      Rng rng = Rng::Derive(seed, {kObjectSurfaceKey, static_cast<uint64_t>(r.frame),
                                   static_cast<uint64_t>(r.instance)});
      Vec3f lo, hi;
      shape.mesh.Bounds(&lo, &hi);
      const double opening = shape.articulation.valid ? shape.articulation.opening_angle / kDeg
                                                      : std::numeric_limits<double>::quiet_NaN();
      out[i] = ShapeSample{PointSet(SampleSurface(shape.mesh, options.dense_points, rng)),
                           (hi - lo).cast<double>(), opening};
    }
  });
  std::vector<ShapeSample> samples;
  samples.reserve(out.size());
  for (auto& s : out) samples.push_back(std::move(*s));
  return samples;
}

}  // namespace rbpsim::coverage
