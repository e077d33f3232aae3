#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "scene/sensor.h"
#include "testing/float_values.h"

namespace rbpsim::scene {
namespace {

constexpr double kDeg = M_PI / 180.0;

int CountZero(const DepthImage& d) {
  int n = 0;
  for (float z : d.data) n += z == 0;
  return n;
}

TEST(IncidenceDropout, RateMatchesOneMinusCosTheta) {
  Camera camera;
  const int n = camera.width * camera.height;
  for (double theta_deg : {20.0, 45.0, 70.0}) {
    for (double level : {0.5, 1.0}) {
      IncidenceDropoutOptions options;
      SensorModel model;
      model.Add(MakeIncidenceDropout(options));
      Image<float> incidence(camera.width, camera.height, 1, static_cast<float>(theta_deg * kDeg));
      DepthImage depth(camera.width, camera.height, 1, 1.0f);
      model.Apply({camera, &incidence, level}, 7, 0, &depth);
      const double p = level * (1 - std::cos(theta_deg * kDeg));
      EXPECT_DOUBLE_EQ(IncidenceDropoutProbability(options, level, theta_deg * kDeg), p);
      const double rate = static_cast<double>(CountZero(depth)) / n;
      EXPECT_NEAR(rate, p, 5 * std::sqrt(p * (1 - p) / n)) << theta_deg << " level " << level;
    }
  }
}

// A box (columns [200, 300)) at z_f in front of a wall at z_b. With the
// projector at +x by b, the wall left of the box is unlit over
// f·b·(1/z_f - 1/z_b) columns (formats_and_sensors.md §3, "projector shadow").
TEST(Shadow, ShadowWidthMatchesClosedForm) {
  Camera camera;
  for (double baseline : {0.075, -0.05}) {
    for (double z_f : {0.6, 0.9}) {
      const double z_b = 1.5;
      DepthImage depth(camera.width, camera.height, 1, static_cast<float>(z_b));
      for (int v = 100; v < 300; ++v)
        for (int u = 200; u < 300; ++u) depth.at(u, v) = static_cast<float>(z_f);
      ShadowOptions options;
      options.baseline_m = baseline;
      SensorModel model;
      model.Add(MakeShadow(options));
      model.Apply({camera, nullptr, 1.0}, 1, 0, &depth);
      const double width = camera.fx * std::fabs(baseline) * (1 / z_f - 1 / z_b);
      for (int v : {100, 200, 299}) {
        int shadow = 0, box = 0;
        for (int u = 0; u < camera.width; ++u) {
          if (depth.at(u, v) == 0) ++shadow;
          if (depth.at(u, v) == static_cast<float>(z_f)) ++box;
        }
        EXPECT_EQ(box, 100);  // the nearest surface is always lit
        EXPECT_NEAR(shadow, width, 1.0) << "b=" << baseline << " z_f=" << z_f;
        // The shadow sits on the side away from the projector.
        const int probe = baseline > 0 ? 199 : 300;
        EXPECT_EQ(depth.at(probe, v), 0.0f);
      }
      for (int u = 0; u < camera.width; ++u) EXPECT_EQ(depth.at(u, 50), z_b);  // rows without box
    }
  }
}

TEST(Shadow, SlantedSurfaceCastsNoShadowOnItself) {
  Camera camera;
  DepthImage depth(camera.width, camera.height);
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) depth.at(u, v) = 0.5f + 0.004f * u;  // 4 mm per px
  SensorModel model;
  model.Add(MakeShadow({}));
  model.Apply({camera, nullptr, 1.0}, 1, 0, &depth);
  EXPECT_EQ(CountZero(depth), 0);
}

TEST(EdgeDropout, ProbabilityOneRemovesExactlyTheBoundary) {
  Camera camera;
  DepthImage depth(camera.width, camera.height, 1, 0.0f);
  for (int v = 100; v < 150; ++v)
    for (int u = 100; u < 180; ++u) depth.at(u, v) = 1.0f;
  EdgeDropoutOptions options;
  options.prob = 1.0;
  SensorModel model;
  model.Add(MakeEdgeDropout(options));
  DepthImage out = depth;
  model.Apply({camera, nullptr, 1.0}, 1, 0, &out);
  // The 80x50 rectangle loses its one-pixel rim: 80*50 - 78*48 pixels.
  EXPECT_EQ(CountZero(out) - CountZero(depth), 80 * 50 - 78 * 48);
  options.width_px = 2;
  SensorModel wide;
  wide.Add(MakeEdgeDropout(options));
  out = depth;
  wide.Apply({camera, nullptr, 1.0}, 1, 0, &out);
  EXPECT_EQ(CountZero(out) - CountZero(depth), 80 * 50 - 76 * 46);
}

// Noise far above the jump threshold must not fake edges: discontinuities
// come from the clean render.
TEST(EdgeDropout, UsesTheCleanDepthForDiscontinuities) {
  Camera camera;
  DepthImage clean(camera.width, camera.height, 1, 0.0f);
  for (int v = 100; v < 150; ++v)
    for (int u = 100; u < 180; ++u) clean.at(u, v) = 1.0f;
  GaussianNoiseOptions noise;
  noise.sigma_m = 0.05;
  EdgeDropoutOptions options;
  options.prob = 1.0;
  SensorModel model;
  model.Add(MakeGaussianNoise(noise));
  model.Add(MakeEdgeDropout(options));
  DepthImage out = clean;
  SensorContext context{camera, nullptr, 1.0, &clean};
  model.Apply(context, 1, 0, &out);
  EXPECT_EQ(CountZero(out) - CountZero(clean), 80 * 50 - 78 * 48);
}

TEST(RandomHoles, DroppedAreaMatchesPoissonDiscs) {
  Camera camera;
  RandomHolesOptions options;
  options.mean_count = 3;
  options.radius_min_px = options.radius_max_px = 5;
  SensorModel model;
  model.Add(MakeRandomHoles(options));
  double total = 0;
  const int frames = 400;
  for (int f = 0; f < frames; ++f) {
    DepthImage depth(camera.width, camera.height, 1, 1.0f);
    model.Apply({camera, nullptr, 1.0}, 9, f, &depth);
    total += CountZero(depth);
  }
  // Each disc covers ~pi r^2 = 78.5 px (minus border and overlap losses of a few %).
  const double expected = 3 * M_PI * 25;
  EXPECT_NEAR(total / frames, expected, 0.1 * expected);
}

TEST(RandomHoles, PixelDropoutRate) {
  Camera camera;
  RandomHolesOptions options;
  options.mean_count = 0;
  options.pixel_prob = 0.2;  // "one public implementation uses 20%"
  SensorModel model;
  model.Add(MakeRandomHoles(options));
  DepthImage depth(camera.width, camera.height, 1, 1.0f);
  model.Apply({camera, nullptr, 1.0}, 9, 0, &depth);
  const double n = depth.data.size();
  EXPECT_NEAR(CountZero(depth) / n, 0.2, 5 * std::sqrt(0.16 / n));
}

TEST(RangeClipAndQuantize, Exact) {
  Camera camera;
  camera.width = 4;
  camera.height = 1;
  DepthImage depth(4, 1);
  depth.data = {0.3f, 0.41234f, 3.9996f, 4.2f};
  SensorModel model;
  model.Add(MakeRangeClip({}));
  model.Add(MakeQuantize({}));
  model.Apply({camera, nullptr, 0.0}, 1, 0, &depth);  // level 0: still clipped and quantized
  EXPECT_EQ(depth.data[0], 0.0f);
  EXPECT_FLOAT_EQ(depth.data[1], 0.412f);
  EXPECT_FLOAT_EQ(depth.data[2], 4.0f);
  EXPECT_EQ(depth.data[3], 0.0f);
  RangeClipOptions bad;
  bad.min_m = 2;
  bad.max_m = 1;
  EXPECT_THROW(MakeRangeClip(bad), InputError);
}

// The vector loops of the range clip and the quantizer equal the scalar
// rules (double comparisons and rounding of the float depth) on the bounds
// and their neighbouring floats, NaN, infinities and a sweep of float bit
// patterns (the quantizer's in the range where the rule is defined).
TEST(RangeClipAndQuantize, EqualTheScalarRulesOnHostileValues) {
  std::vector<float> values = {0.0f,
                               -0.0f,
                               std::numeric_limits<float>::quiet_NaN(),
                               std::numeric_limits<float>::infinity(),
                               -std::numeric_limits<float>::infinity(),
                               1e-30f,
                               3.0f};
  for (double bound : {0.25, 0.4, 1.3, 4.0, 0.1 + 0.2})
    testing::AppendFloatNeighbours(bound, &values);
  testing::AppendFloatBitPatterns(40009, &values);
  Camera camera;
  camera.width = static_cast<int>(values.size());
  camera.height = 1;
  auto same = [](float a, float b) { return std::memcmp(&a, &b, 4) == 0; };
  for (auto [lo, hi] :
       {std::pair{0.4, 4.0}, {0.1 + 0.2, 1.3}, {1.3, 4.0}, {0.25, 0.4}, {0.0, 1e30}}) {
    RangeClipOptions o;
    o.min_m = lo;
    o.max_m = hi;
    DepthImage depth(camera.width, 1);
    depth.data = values;
    Rng rng(1);
    MakeRangeClip(o)->Apply({camera, nullptr, 1.0}, rng, &depth);
    size_t wrong = 0;
    for (size_t i = 0; i < values.size(); ++i) {
      const float z = values[i];
      wrong += !same(depth.data[i], (z < lo || z > hi) ? 0.0f : z);
    }
    EXPECT_EQ(wrong, 0u) << lo << " " << hi;
  }
  for (double step : {0.001, 0.0005, 0.3}) {
    std::vector<float> in;  // where z / step + 0.5 fits an int64 (the rule's cast)
    for (float z : values)
      if (!(z > 0) || z / step < 1e18) in.push_back(z);
    in.push_back(static_cast<float>(3e9 * step));  // beyond int32, within int64
    in.push_back(static_cast<float>(2147483647.6 * step));
    QuantizeOptions o;
    o.step_m = step;
    DepthImage depth(static_cast<int>(in.size()), 1);
    depth.data = in;
    Rng rng(1);
    camera.width = depth.width;
    MakeQuantize(o)->Apply({camera, nullptr, 1.0}, rng, &depth);
    size_t wrong = 0;
    for (size_t i = 0; i < in.size(); ++i) {
      float z = in[i];
      if (z > 0) z = static_cast<float>(static_cast<int64_t>(z / step + 0.5) * step);
      wrong += !same(depth.data[i], z);
    }
    EXPECT_EQ(wrong, 0u) << step;
  }
}

TEST(SamplePoisson, MeanAndVariance) {
  Rng rng(3);
  for (double mean : {0.5, 4.0, 70.0}) {
    double sum = 0, sum2 = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      const int k = SamplePoisson(rng, mean);
      sum += k;
      sum2 += double(k) * k;
    }
    const double m = sum / n, var = sum2 / n - m * m;
    EXPECT_NEAR(m, mean, 5 * std::sqrt(mean / n));
    EXPECT_NEAR(var, mean, 0.05 * mean + 0.02);
  }
}

}  // namespace
}  // namespace rbpsim::scene
