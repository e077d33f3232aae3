// Noise stages: Gaussian, Kinect v1 (Nguyen et al. 2012), disparity
// quantization (Barron & Malik 2013; Handa et al. 2014).

#include <algorithm>
#include <cmath>
#include <vector>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "core/error.h"
#include "scene/fast_normal.h"
#include "scene/sensor.h"

namespace rbpsim::scene {
namespace {

constexpr double kHalfPi = 1.5707963267948966;

// Exact sampler of round(N(0, sigma^2)) for sigma on a 0.01 px grid up to
// kMaxTableSigma: per sigma, the cumulative probabilities of |k| = 0, 1, ...
// (P(|round X| <= j) = 2 Phi((j + 1/2) / sigma) - 1), of which a draw's |k|
// is the count below it (Sample), plus a sign bit. Two 32-bit halves of one
// NextU64 give the two offsets, ~10x cheaper than two Box-Muller normals.
constexpr double kMaxTableSigma = 3.0;
constexpr int kSigmaBins = 300;
constexpr int kMaxOffset = 16;

class RoundedNormalTable {
 public:
  RoundedNormalTable() {
    for (int b = 0; b <= kSigmaBins; ++b) {
      const double sigma = std::max(1e-3, kMaxTableSigma * b / kSigmaBins);
      for (int j = 0; j < kMaxOffset; ++j) {
        const double cdf = std::erf((j + 0.5) / (sigma * std::sqrt(2.0)));  // 2 Phi - 1
        const auto c = static_cast<uint32_t>(std::min(4294967295.0, cdf * 4294967296.0));
        biased_[b][j] = static_cast<int32_t>(c ^ 0x80000000u);  // unsigned order as signed
      }
    }
  }
  static bool Covers(double sigma) { return sigma <= kMaxTableSigma; }
  /// round(N(0, sigma^2)) from 32 random bits (sigma within Covers).
  int Sample(double sigma, uint32_t bits) const {
    const int b = static_cast<int>(sigma * (kSigmaBins / kMaxTableSigma) + 0.5);
    const uint32_t u = (bits << 1) | 1u;  // 31 bits of magnitude, the lowest bit is the sign
    // |k| = the first j with cumulative[j] >= u, kMaxOffset at most: the row
    // is nondecreasing, so that is the count of entries below u, taken without
    // a branch to mispredict (a scan's exit was taken at random, twice per
    // pixel) and, in SSE2, 4 entries per compare.
    const int32_t x = static_cast<int32_t>(u ^ 0x80000000u);
    const int32_t* row = biased_[b];
#ifdef __SSE2__
    const __m128i xs = _mm_set1_epi32(x);
    const auto* r = reinterpret_cast<const __m128i*>(row);
    __m128i below = _mm_add_epi32(  // -1 per entry below u
        _mm_add_epi32(_mm_cmpgt_epi32(xs, _mm_load_si128(r)),
                      _mm_cmpgt_epi32(xs, _mm_load_si128(r + 1))),
        _mm_add_epi32(_mm_cmpgt_epi32(xs, _mm_load_si128(r + 2)),
                      _mm_cmpgt_epi32(xs, _mm_load_si128(r + 3))));
    below = _mm_add_epi32(below, _mm_shuffle_epi32(below, 0x4e));
    below = _mm_add_epi32(below, _mm_shuffle_epi32(below, 0xb1));
    const int j = -_mm_cvtsi128_si32(below);
#else
    int j = 0;
    for (int k = 0; k < kMaxOffset; ++k) j += row[k] < x;
#endif
    return (bits >> 31) ? -j : j;
  }

 private:
  static_assert(kMaxOffset == 16, "Sample compares 4 x 4 entries");
  // cumulative[j] = P(|round X| <= j) · 2^32 (clipped) xor 2^31, for
  // j < kMaxOffset; |k| = kMaxOffset where u is above them all.
  alignas(64) int32_t biased_[kSigmaBins + 1][kMaxOffset];
};

const RoundedNormalTable& RoundedNormals() {
  static const RoundedNormalTable table;
  return table;
}

class GaussianNoise : public DepthStage {
 public:
  explicit GaussianNoise(const GaussianNoiseOptions& options) : options_(options) {}
  std::string Name() const override { return "gaussian"; }
  void Apply(const SensorContext& context, Rng& rng, DepthImage* depth) const override {
    const double sigma = context.level * options_.sigma_m;
    if (sigma <= 0) return;
    const uint64_t key = rng.NextU64();
    for (size_t i = 0; i < depth->data.size(); ++i) {
      float& z = depth->data[i];
      if (z <= 0) continue;
      CounterRng pixel(key, i);
      z = static_cast<float>(std::max(0.0, z + sigma * FastNormal(pixel)));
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
    const uint64_t lateral_key = rng.NextU64(), axial_key = rng.NextU64();
    // Per row, the clamped incidence angles first (no draws, so the compiler
    // vectorises it), then each pixel's own draws.
    std::vector<double> theta(w);
    auto row_angles = [&](int v) {
      const float* inc = context.incidence ? &context.incidence->at(0, v) : nullptr;
      const double max_angle = options_.max_angle_rad;
      for (int u = 0; u < w; ++u)
        theta[u] = std::clamp(static_cast<double>(inc ? inc[u] : 0.0f), 0.0, max_angle);
    };
    if (options_.lateral) {
      // Resample from the clean input so shifts do not compound.
      const DepthImage source = *depth;
      const RoundedNormalTable& table = RoundedNormals();
      std::vector<double> sigma(w);
      for (int v = 0; v < h; ++v) {
        row_angles(v);
        for (int u = 0; u < w; ++u) sigma[u] = level * NguyenLateralSigmaPx(theta[u]);
        float* out = &depth->at(0, v);
        for (int u = 0; u < w; ++u) {
          const double sigma_px = sigma[u];
          CounterRng pixel(lateral_key, static_cast<uint64_t>(v) * w + u);
          int su, sv;
          if (RoundedNormalTable::Covers(sigma_px)) {
            const uint64_t bits = pixel.NextU64();
            su = u + table.Sample(sigma_px, static_cast<uint32_t>(bits));
            sv = v + table.Sample(sigma_px, static_cast<uint32_t>(bits >> 32));
          } else {
            su = u + static_cast<int>(std::lround(sigma_px * FastNormal(pixel)));
            sv = v + static_cast<int>(std::lround(sigma_px * FastNormal(pixel)));
          }
          // Unshifted pixels read their own value (out[u] is still source's):
          // a store either way, not a branch on the draw.
          if (source.Contains(su, sv)) out[u] = source.at(su, sv);
        }
      }
    }
    if (options_.axial) {
      for (int v = 0; v < h; ++v) {
        row_angles(v);
        float* row = &depth->at(0, v);
        for (int u = 0; u < w; ++u) {
          float& z = row[u];
          if (z <= 0) continue;
          const double sigma = level * NguyenAxialSigma(z, theta[u]);
          CounterRng pixel(axial_key, static_cast<uint64_t>(v) * w + u);
          z = static_cast<float>(std::max(0.0, z + sigma * FastNormal(pixel)));
        }
      }
    }
  }

 private:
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
    const uint64_t key = rng.NextU64();
    for (size_t i = 0; i < depth->data.size(); ++i) {
      float& z = depth->data[i];
      if (z <= 0) continue;
      double d = fb / z;
      if (sigma > 0) {
        CounterRng pixel(key, i);
        d += sigma * FastNormal(pixel);
      }
      // d > 0 in practice; truncation of x + 0.5 rounds like std::round without a libm call.
      d = d > 0 ? static_cast<double>(static_cast<int64_t>(d * steps + 0.5)) / steps : 0.0;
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
