#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "scene/sensor.h"

namespace rbpsim::scene {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct ErrorStats {
  double mean = 0, std = 0;
  int count = 0;
};

ErrorStats Stats(const DepthImage& noisy, double z0) {
  ErrorStats s;
  double sum = 0, sum2 = 0;
  for (float z : noisy.data) {
    if (z <= 0) continue;
    sum += z - z0;
    sum2 += (z - z0) * (z - z0);
    ++s.count;
  }
  s.mean = sum / s.count;
  s.std = std::sqrt(sum2 / s.count - s.mean * s.mean);
  return s;
}

TEST(NguyenModel, AxialSigmaMatchesPublishedNumbers) {
  // formats_and_sensors.md §3: 1.20 mm at 0.4 m, 1.28 at 0.6, 1.88 at 1.0, 3.94 at 1.6.
  EXPECT_NEAR(NguyenAxialSigma(0.4, 0.3), 0.00120, 5e-6);
  EXPECT_NEAR(NguyenAxialSigma(0.6, 0.3), 0.00128, 5e-6);
  EXPECT_NEAR(NguyenAxialSigma(1.0, 0.3), 0.00188, 5e-6);
  EXPECT_NEAR(NguyenAxialSigma(1.6, 0.3), 0.00394, 5e-6);
  // The angular term only beyond 60 degrees, then it grows.
  EXPECT_DOUBLE_EQ(NguyenAxialSigma(1.0, 59 * kDeg), NguyenAxialSigma(1.0, 0));
  const double t = 75 * kDeg;
  EXPECT_NEAR(NguyenAxialSigma(1.0, t), 0.00188 + 0.0001 * std::pow(t / (M_PI / 2 - t), 2), 5e-6);
  EXPECT_NEAR(NguyenLateralSigmaPx(0), 0.8, 1e-12);
  EXPECT_NEAR(NguyenLateralSigmaPx(M_PI / 4), 0.835, 1e-12);
}

// A plane at constant z, fronto-parallel (or tilted through the incidence
// image): the sample std of z' - z over the whole frame must match sigma_z(z, theta).
TEST(KinectNoise, SampleStdMatchesSigmaAtSeveralDepths) {
  Camera camera;
  auto stage = MakeKinectNoise({});
  SensorModel model;
  model.Add(MakeKinectNoise({}));
  for (double theta_deg : {0.0, 70.0}) {
    Image<float> incidence(camera.width, camera.height, 1, static_cast<float>(theta_deg * kDeg));
    for (double z0 : {0.5, 1.0, 1.6, 2.5}) {
      DepthImage depth(camera.width, camera.height, 1, static_cast<float>(z0));
      SensorContext context{camera, &incidence, 1.0};
      model.Apply(context, /*seed=*/11, /*frame=*/static_cast<uint64_t>(z0 * 10), &depth);
      const ErrorStats s = Stats(depth, z0);
      const double sigma = NguyenAxialSigma(z0, theta_deg * kDeg);
      EXPECT_EQ(s.count, camera.width * camera.height);
      EXPECT_NEAR(s.std, sigma, 0.05 * sigma) << "z=" << z0 << " theta=" << theta_deg;
      EXPECT_LT(std::fabs(s.mean), 5 * sigma / std::sqrt(s.count)) << "z=" << z0;
    }
  }
}

TEST(KinectNoise, LevelScalesTheStd) {
  Camera camera;
  SensorModel model;
  model.Add(MakeKinectNoise({}));
  for (double level : {0.5, 2.0}) {
    DepthImage depth(camera.width, camera.height, 1, 1.2f);
    model.Apply({camera, nullptr, level}, 3, 0, &depth);
    const double sigma = level * NguyenAxialSigma(1.2, 0);
    EXPECT_NEAR(Stats(depth, 1.2).std, sigma, 0.05 * sigma);
  }
  DepthImage depth(camera.width, camera.height, 1, 1.2f);
  model.Apply({camera, nullptr, 0.0}, 3, 0, &depth);
  for (float z : depth.data) ASSERT_EQ(z, 1.2f);
}

TEST(KinectNoise, LateralShiftJagsEdgesOnly) {
  Camera camera;
  camera.width = 200;
  camera.height = 100;
  KinectNoiseOptions options;
  options.axial = false;
  SensorModel model;
  model.Add(MakeKinectNoise(options));
  DepthImage depth(camera.width, camera.height, 1, 2.0f);
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < 100; ++u) depth.at(u, v) = 1.0f;
  model.Apply({camera, nullptr, 1.0}, 5, 0, &depth);
  int changed_near_edge = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const float expected = u < 100 ? 1.0f : 2.0f;
      const float z = depth.at(u, v);
      ASSERT_TRUE(z == 1.0f || z == 2.0f);  // values move, they are not invented
      if (std::abs(u - 99.5) > 6) {
        ASSERT_EQ(z, expected) << u << "," << v;  // 6 px is > 7 sigma_L
      } else {
        changed_near_edge += z != expected;
      }
    }
  }
  // Each edge-adjacent pixel flips with P(|N(0,0.8)| rounds across) ~ 0.27.
  EXPECT_GT(changed_near_edge, 40);
}

TEST(GaussianNoise, StdIsLevelTimesSigma) {
  Camera camera;
  GaussianNoiseOptions options;
  options.sigma_m = 0.003;
  SensorModel model;
  model.Add(MakeGaussianNoise(options));
  DepthImage depth(camera.width, camera.height, 1, 1.0f);
  depth.at(3, 3) = 0;  // holes stay holes
  model.Apply({camera, nullptr, 1.5}, 1, 0, &depth);
  EXPECT_EQ(depth.at(3, 3), 0.0f);
  EXPECT_NEAR(Stats(depth, 1.0).std, 0.0045, 0.05 * 0.0045);
}

TEST(DisparityQuantization, DepthsLieOnTheDisparityGrid) {
  Camera camera;
  DisparityQuantizationOptions options;
  options.sigma_px = 0;
  SensorModel model;
  model.Add(MakeDisparityQuantization(options));
  const double fb = camera.fx * options.baseline_m;
  DepthImage depth(camera.width, camera.height, 1);
  for (size_t i = 0; i < depth.data.size(); ++i)
    depth.data[i] = 0.5f + 2.5f * i / depth.data.size();
  const DepthImage clean = depth;
  model.Apply({camera, nullptr, 1.0}, 1, 0, &depth);
  std::set<float> levels;
  for (size_t i = 0; i < depth.data.size(); ++i) {
    const double z = depth.data[i], z0 = clean.data[i];
    const double steps = fb / z * 8;  // an integer number of 1/8 px
    ASSERT_NEAR(steps, std::round(steps), 1e-3 * steps);
    // Half a disparity step: dz = z^2 / (f b) * (1/16).
    ASSERT_LE(std::fabs(z - z0), z0 * z0 / fb / 16 * 1.01 + 1e-6);
    levels.insert(depth.data[i]);
  }
  // Far depths quantize coarsely: far fewer distinct values than pixels.
  EXPECT_LT(levels.size(), 3000u);
  EXPECT_GT(levels.size(), 100u);
}

TEST(SensorModel, SameSeedAndFrameGiveIdenticalDepth) {
  Camera camera;
  SensorModel model = MakeKinectV1Model();
  EXPECT_EQ(model.Describe(),
            "shadow+edge_dropout+kinect+disparity+incidence_dropout+holes+range_clip+quantize");
  DepthImage base(camera.width, camera.height, 1, 1.0f);
  for (int v = 100; v < 200; ++v)
    for (int u = 200; u < 300; ++u) base.at(u, v) = 0.7f;
  Image<float> incidence(camera.width, camera.height, 1, 0.5f);
  auto run = [&](uint64_t seed, uint64_t frame) {
    DepthImage d = base;
    model.Apply({camera, &incidence, 1.0}, seed, frame, &d);
    return d.data;
  };
  EXPECT_EQ(run(1, 2), run(1, 2));
  EXPECT_NE(run(1, 2), run(1, 3));
  EXPECT_NE(run(1, 2), run(2, 2));
  // Output is in whole millimetres inside the range.
  for (float z : run(1, 2)) {
    if (z == 0) continue;
    ASSERT_NEAR(z * 1000, std::round(z * 1000), 1e-3);
    ASSERT_GE(z, 0.25f);
  }
}

TEST(SensorOptions, BadValuesAreInputErrors) {
  GaussianNoiseOptions g;
  g.sigma_m = -1;
  EXPECT_THROW(MakeGaussianNoise(g), InputError);
  KinectNoiseOptions k;
  k.max_angle_rad = 2.0;
  EXPECT_THROW(MakeKinectNoise(k), InputError);
  DisparityQuantizationOptions d;
  d.subpixel_steps = 0;
  EXPECT_THROW(MakeDisparityQuantization(d), InputError);
}

}  // namespace
}  // namespace rbpsim::scene

namespace rbpsim::scene {
namespace {

// Every pixel holds its own index as depth, so the output tells which source
// pixel each one copied: the offsets must be round(N(0, sigma_L^2)), whose
// variance is sigma^2 + 1/12 (Sheppard's correction) for sigma >= ~0.5.
TEST(KinectNoise, LateralOffsetsFollowTheRoundedNormal) {
  Camera camera;
  KinectNoiseOptions options;
  options.axial = false;
  SensorModel model;
  model.Add(MakeKinectNoise(options));
  for (double theta_deg : {0.0, 75.0}) {
    for (double level : {1.0, 3.0}) {
      Image<float> incidence(camera.width, camera.height, 1,
                             static_cast<float>(theta_deg * M_PI / 180));
      DepthImage depth(camera.width, camera.height);
      for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = 1.0f + static_cast<float>(i);
      model.Apply({camera, &incidence, level}, 2, 0, &depth);
      double sum2 = 0, sum = 0;
      int n = 0;
      for (int v = 20; v < camera.height - 20; ++v) {
        for (int u = 20; u < camera.width - 20; ++u) {
          const int source = static_cast<int>(depth.at(u, v)) - 1;
          const int du = source % camera.width - u;
          sum += du;
          sum2 += du * du;
          ++n;
        }
      }
      const double sigma = level * NguyenLateralSigmaPx(theta_deg * M_PI / 180);
      EXPECT_NEAR(sum2 / n, sigma * sigma + 1.0 / 12, 0.03 * (sigma * sigma + 1.0 / 12))
          << theta_deg << " " << level;
      EXPECT_NEAR(sum / n, 0.0, 0.02);
    }
  }
}

// A change at one pixel (a hole appears, as where a silhouette moves by a
// pixel on another ray-casting path) changes the sensor's output only near
// that pixel: every stage draws per pixel (CounterRng), so the draws of the
// other pixels do not shift (issue 19). Lateral resampling reaches 16 px,
// edge dropout its width, the projector shadow its own row.
TEST(SensorModel, AChangeAtOnePixelStaysNearIt) {
  Camera camera;
  SensorModel model = MakeKinectV1Model();
  model.Add(MakeGaussianNoise({}));
  RandomHolesOptions holes;
  holes.pixel_prob = 0.05;
  model.Add(MakeRandomHoles(holes));
  DepthImage base(camera.width, camera.height, 1, 1.0f);
  for (int v = 100; v < 300; ++v)
    for (int u = 200; u < 400; ++u) base.at(u, v) = 0.7f;
  Image<float> incidence(camera.width, camera.height, 1, 0.5f);
  DepthImage changed = base;
  const int cu = 60, cv = 40;  // early in raster order: most pixels come after it
  changed.at(cu, cv) = 0.0f;
  auto run = [&](const DepthImage& clean) {
    DepthImage d = clean;
    model.Apply({camera, &incidence, 1.0, &clean}, 7, 3, &d);
    return d;
  };
  const DepthImage a = run(base), b = run(changed);
  int differing_far = 0, differing_near = 0, compared = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const bool near = (std::abs(v - cv) <= 20 && std::abs(u - cu) <= 20) || v == cv;
      const bool differs = a.at(u, v) != b.at(u, v);
      (near ? differing_near : differing_far) += differs;
      compared += !near;
    }
  }
  EXPECT_GT(differing_near, 0);  // the hole itself
  EXPECT_EQ(differing_far, 0) << "of " << compared << " pixels away from the change";
}

}  // namespace
}  // namespace rbpsim::scene
