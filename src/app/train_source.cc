#include "app/train_source.h"

#include <algorithm>
#include <string>

#include "core/error.h"
#include "core/parallel.h"

namespace rbpsim::app {
namespace {

constexpr uint64_t kModelStream = 0x30de'0001;

// Area-weighted random surface points of a NOCS-frame mesh, centred NOCS.
Points3f SurfacePoints(const TriangleMesh& mesh, int n, Rng& rng) {
  Points3f out(mesh.faces.empty() ? 0 : n, 3);
  if (mesh.faces.empty()) return out;
  std::vector<double> cum(mesh.faces.size());
  double total = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Vec3i& t = mesh.faces[f];
    const Vec3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    total += 0.5 * static_cast<double>((b - a).cross(c - a).norm());
    cum[f] = total;
  }
  for (int i = 0; i < n; ++i) {
    const double r = rng.Uniform() * total;
    const size_t f =
        std::min<size_t>(std::lower_bound(cum.begin(), cum.end(), r) - cum.begin(), cum.size() - 1);
    const Vec3i& t = mesh.faces[f];
    double u = rng.Uniform(), v = rng.Uniform();
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const Vec3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    out.row(i) =
        (a + static_cast<float>(u) * (b - a) + static_cast<float>(v) * (c - a)).transpose();
  }
  return out;
}

}  // namespace

SceneSampleSource::SceneSampleSource(scene::Suite suite, int64_t first_frame, int model_points,
                                     int chunk_frames)
    : synth_(std::move(suite)),
      model_points_(model_points),
      chunk_frames_(std::max(1, chunk_frames)),
      next_frame_(first_frame) {
  if (synth_.NumFrames() < 1) ThrowInputError("{}: suite has no frames", synth_.suite().path);
}

std::string SceneSampleSource::Describe() const {
  return fmt::format("suite {} ({}, seed {})", synth_.suite().name, synth_.suite().path,
                     synth_.suite().seed);
}

std::vector<pose::TrainSample> SceneSampleSource::FrameSamples(int64_t frame) const {
  const int k = static_cast<int>(frame % synth_.NumFrames());
  const scene::Observation obs = synth_.Synthesize(k);
  std::vector<ObjectSample> objects = scene::ExtractSamples(obs);
  std::vector<pose::TrainSample> out;
  for (ObjectSample& o : objects) {
    pose::TrainSample s;
    for (const scene::SceneObject& so : obs.scene.objects) {
      if (so.instance_id != o.instance) continue;
      s.articulation = so.shape.articulation;
      Rng rng = Rng::Derive(synth_.suite().seed, {static_cast<uint64_t>(k),
                                                  static_cast<uint64_t>(o.instance), kModelStream});
      s.model = SurfacePoints(so.shape.mesh, model_points_, rng);
    }
    s.object = std::move(o);
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<pose::TrainSample> SceneSampleSource::Next(int count) {
  std::vector<pose::TrainSample> out;
  while (static_cast<int>(out.size()) < count) {
    if (ready_.empty()) {
      std::vector<std::vector<pose::TrainSample>> chunk(static_cast<size_t>(chunk_frames_));
      const int64_t base = next_frame_;
      ParallelFor(0, chunk_frames_, [&](int i) { chunk[i] = FrameSamples(base + i); });
      for (auto& c : chunk) ready_.push_back(std::move(c));
    }
    std::vector<pose::TrainSample> frame = std::move(ready_.front());
    ready_.pop_front();
    ++next_frame_;
    for (auto& s : frame) {
      if (static_cast<int>(out.size()) < count) out.push_back(std::move(s));
    }
  }
  return out;
}

std::string SceneSampleSource::State() const { return std::to_string(next_frame_); }

void SceneSampleSource::Restore(const std::string& state) {
  try {
    size_t used = 0;
    const long long v = std::stoll(state, &used);
    if (used != state.size() || v < 0) throw std::invalid_argument(state);
    next_frame_ = v;
  } catch (const std::exception&) {
    ThrowInputError("bad scene-source state \"{}\" (expected a frame index)", state);
  }
  ready_.clear();
}

}  // namespace rbpsim::app
