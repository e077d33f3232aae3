// Noise stages: Gaussian, Kinect v1 (Nguyen et al. 2012), disparity
// quantization (Barron & Malik 2013; Handa et al. 2014).

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "scene/sensor.h"

namespace rbpsim::scene {
namespace {

constexpr double kHalfPi = 1.5707963267948966;

class GaussianNoise : public DepthStage {
 public:
  explicit GaussianNoise(const GaussianNoiseOptions& options) : options_(options) {}
  std::string Name() const override { return "gaussian"; }
  void Apply(const SensorContext& context, Rng& rng, DepthImage* depth) const override {
    const double sigma = context.level * options_.sigma_m;
    if (sigma <= 0) return;
    for (float& z : depth->data) {
      if (z > 0) z = static_cast<float>(std::max(0.0, z + rng.Normal(0.0, sigma)));
    }
  }

 private:
  GaussianNoiseOptions options_;
};

class KinectNoise : public DepthStage {
 public:
  explicit KinectNoise(const KinectNoiseOptions& options) : options_(options) {}
  std::string Name() const override { return "kinect"; }

  void Apply(const SensorContext& context, Rng& rng, DepthImage* depth) const override {
    const double level = context.level;
    if (level <= 0) return;
    const int w = depth->width, h = depth->height;
    if (options_.lateral) {
      // Resample from the clean input so shifts do not compound.
      const DepthImage source = *depth;
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          const double theta = Angle(context, u, v);
          const double sigma_px = level * NguyenLateralSigmaPx(theta);
          const int su = u + static_cast<int>(std::lround(rng.Normal(0.0, sigma_px)));
          const int sv = v + static_cast<int>(std::lround(rng.Normal(0.0, sigma_px)));
          if (source.Contains(su, sv)) depth->at(u, v) = source.at(su, sv);
        }
      }
    }
    if (options_.axial) {
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          float& z = depth->at(u, v);
          if (z <= 0) continue;
          const double sigma = level * NguyenAxialSigma(z, Angle(context, u, v));
          z = static_cast<float>(std::max(0.0, z + rng.Normal(0.0, sigma)));
        }
      }
    }
  }

 private:
  double Angle(const SensorContext& context, int u, int v) const {
    return std::clamp(static_cast<double>(context.Incidence(u, v)), 0.0, options_.max_angle_rad);
  }
  KinectNoiseOptions options_;
};

class DisparityQuantization : public DepthStage {
 public:
  explicit DisparityQuantization(const DisparityQuantizationOptions& options) : options_(options) {}
  std::string Name() const override { return "disparity"; }

  void Apply(const SensorContext& context, Rng& rng, DepthImage* depth) const override {
    if (context.level <= 0) return;
    const double f = options_.focal_px > 0 ? options_.focal_px : context.camera.fx;
    const double fb = f * options_.baseline_m;
    const double steps = options_.subpixel_steps;
    const double sigma = context.level * options_.sigma_px;
    for (float& z : depth->data) {
      if (z <= 0) continue;
      double d = fb / z;
      if (sigma > 0) d += rng.Normal(0.0, sigma);
      d = std::round(d * steps) / steps;
      z = d > 0 ? static_cast<float>(fb / d) : 0.0f;
    }
  }

 private:
  DisparityQuantizationOptions options_;
};

}  // namespace

double NguyenAxialSigma(double z, double theta) {
  double sigma = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
  if (theta > kHalfPi / 1.5) {  // beyond 60 degrees
    const double ratio = theta / (kHalfPi - theta);
    sigma += 0.0001 / std::sqrt(z) * ratio * ratio;
  }
  return sigma;
}

double NguyenLateralSigmaPx(double theta) { return 0.8 + 0.035 * theta / (kHalfPi - theta); }

void GaussianNoiseOptions::Check() const {
  if (!(sigma_m >= 0 && std::isfinite(sigma_m))) {
    ThrowInputError("gaussian: sigma must be finite and >= 0 (got {})", sigma_m);
  }
}

void KinectNoiseOptions::Check() const {
  if (!(max_angle_rad > 0 && max_angle_rad < kHalfPi)) {
    ThrowInputError("kinect: max_angle must lie in (0, pi/2) radians (got {})", max_angle_rad);
  }
}

void DisparityQuantizationOptions::Check() const {
  if (!(baseline_m > 0 && std::isfinite(baseline_m))) {
    ThrowInputError("disparity: baseline must be positive (got {})", baseline_m);
  }
  if (!(focal_px >= 0 && std::isfinite(focal_px))) {
    ThrowInputError("disparity: focal must be >= 0, 0 meaning the camera's fx (got {})", focal_px);
  }
  if (!(subpixel_steps >= 1 && std::isfinite(subpixel_steps))) {
    ThrowInputError("disparity: subpixel_steps must be >= 1 (got {})", subpixel_steps);
  }
  if (!(sigma_px >= 0 && std::isfinite(sigma_px))) {
    ThrowInputError("disparity: sigma must be >= 0 (got {})", sigma_px);
  }
}

std::unique_ptr<DepthStage> MakeGaussianNoise(const GaussianNoiseOptions& options) {
  options.Check();
  return std::make_unique<GaussianNoise>(options);
}
std::unique_ptr<DepthStage> MakeKinectNoise(const KinectNoiseOptions& options) {
  options.Check();
  return std::make_unique<KinectNoise>(options);
}
std::unique_ptr<DepthStage> MakeDisparityQuantization(const DisparityQuantizationOptions& options) {
  options.Check();
  return std::make_unique<DisparityQuantization>(options);
}

}  // namespace rbpsim::scene
