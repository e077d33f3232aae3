#pragma once
// Synthetic evaluations for the gate's statistical tests: tabletop-like images
// (3-6 objects of random classes, 0.55-0.95 m from the camera, same-class
// objects apart) scored with the oracle estimator, so a run costs milliseconds
// instead of renders. The oracle's noise for an object depends only on (seed,
// frame, instance): runs with the same seed and different noise levels are
// paired exactly as two estimators on the same frames are.

#include <cmath>
#include <vector>

#include "baselines/oracle.h"
#include "core/draw_vector.h"
#include "core/object_sample.h"
#include "core/pose.h"
#include "core/rng.h"
#include "eval/record.h"

namespace rbpsim::testing {

inline std::vector<ObjectSample> SyntheticObjects(int frames, uint64_t seed = 2022) {
  // Typical metric sizes (m) per class: bottle, bowl, camera, can, laptop, mug.
  const double sizes[kNumCategories][3] = {{0.08, 0.22, 0.08}, {0.16, 0.07, 0.16},
                                           {0.12, 0.09, 0.10}, {0.07, 0.12, 0.07},
                                           {0.32, 0.22, 0.25}, {0.12, 0.10, 0.09}};
  std::vector<ObjectSample> samples;
  for (int f = 0; f < frames; ++f) {
    Rng rng = Rng::Derive(seed, {static_cast<uint64_t>(f)});
    const int count = static_cast<int>(rng.UniformInt(3, 6));
    std::vector<Vec3d> placed;
    for (int i = 0; i < count; ++i) {
      ObjectSample s;
      s.frame = f;
      s.instance = i + 1;
      s.category = kAllCategories[rng.UniformInt(0, kNumCategories - 1)];
      // Objects on a 3 x 2 grid of slots, jittered: boxes never overlap.
      const int slot = i;
      // One fixed order of draws, whatever the compiler (DrawVector).
      const double z = rng.Uniform(0.55, 0.95), jy = rng.Uniform(-0.03, 0.03),
                   jx = rng.Uniform(-0.03, 0.03);
      const Vec3d t(-0.3 + 0.3 * (slot % 3) + jx, -0.1 + 0.25 * (slot / 3) + jy, z);
      const Vec3d axis = DrawVector<3>([&] { return rng.Normal(); }).normalized();
      Box9D gt;
      gt.camera_from_object.R = AxisAngle(axis, rng.Uniform(0, M_PI));
      gt.camera_from_object.t = t;
      const double scale = rng.Uniform(0.8, 1.25);
      const auto& base = sizes[CategoryId(s.category)];
      gt.size = Vec3d(base[0], base[1], base[2]) * scale;
      s.gt = gt;
      s.handle_visible = rng.Bernoulli(0.7);
      samples.push_back(s);
    }
  }
  return samples;
}

/// Oracle records of `objects` with the given noise.
inline std::vector<eval::Record> OracleRecords(const std::vector<ObjectSample>& objects,
                                               const baselines::OracleOptions& options) {
  baselines::OracleEstimator oracle(options);
  const std::vector<PoseEstimate> estimates = oracle.Estimate(objects);
  std::vector<eval::Record> records;
  for (size_t k = 0; k < objects.size(); ++k)
    records.push_back(eval::MakeRecord("synthetic", objects[k], estimates[k]));
  return records;
}

}  // namespace rbpsim::testing
