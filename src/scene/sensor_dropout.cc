// Dropout stages: incidence-angle dropout, edge dropout, projector shadow,
// random holes, the range clip and quantization (formats_and_sensors.md §3).

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "core/error.h"
#include "scene/sensor.h"

namespace rbpsim::scene {
namespace {

class IncidenceDropout : public DepthStage {
 public:
  // p(theta) at level 1 tabulated over [0, pi/2] and interpolated linearly:
  // a cos and a pow per pixel cost more than the rest of the stage.
  static constexpr int kBins = 4096;
  explicit IncidenceDropout(const IncidenceDropoutOptions& options) : options_(options) {
    table_.resize(kBins + 2);
    for (int i = 0; i <= kBins + 1; ++i) {
      const double theta = std::min(i, kBins) * (0.5 * M_PI / kBins);
      table_[i] = options_.scale * std::pow(std::max(0.0, 1.0 - std::cos(theta)), options_.power);
    }
  }
  std::string Name() const override { return "incidence_dropout"; }
  void Apply(const SensorContext& context, Rng& rng, DepthImage* depth) const override {
    if (context.level <= 0 || !context.incidence) return;
    const double to_bin = kBins / (0.5 * M_PI);
    const uint64_t key = rng.NextU64();
    for (int v = 0; v < depth->height; ++v) {
      for (int u = 0; u < depth->width; ++u) {
        float& z = depth->at(u, v);
        if (z <= 0) continue;
        const double x =
            std::clamp(static_cast<double>(context.Incidence(u, v)), 0.0, 0.5 * M_PI) * to_bin;
        const int i = static_cast<int>(x);
        const double p = context.level * (table_[i] + (x - i) * (table_[i + 1] - table_[i]));
        if (p > 0 && CounterRng(key, static_cast<uint64_t>(v) * depth->width + u).Uniform() < p)
          z = 0.0f;
      }
    }
  }

 private:
  IncidenceDropoutOptions options_;
  std::vector<double> table_;
};

class EdgeDropout : public DepthStage {
 public:
  explicit EdgeDropout(const EdgeDropoutOptions& options) : options_(options) {}
  std::string Name() const override { return "edge_dropout"; }
  void Apply(const SensorContext& context, Rng& rng, DepthImage* depth) const override {
    const double p = std::min(1.0, context.level * options_.prob);
    if (p <= 0) return;
    const int w = depth->width, h = depth->height;
    Image<uint8_t> edge(w, h, 1, 0);
    const float jump = static_cast<float>(options_.jump_m);
    const DepthImage& surface = context.clean_depth ? *context.clean_depth : *depth;
    // A pixel is on an edge when a 4-neighbour inside the image has no
    // surface or a depth further than `jump` away. Branch-free, rows at a
    // time, so that it vectorises: a neighbour outside the image is the pixel
    // itself, never apart from its own surface (jump > 0).
    for (int v = 0; v < h; ++v) {
      const float* row = &surface.at(0, v);
      const float* above = v > 0 ? &surface.at(0, v - 1) : row;
      const float* below = v + 1 < h ? &surface.at(0, v + 1) : row;
      uint8_t* out = &edge.at(0, v);
      auto on_edge = [&](int u, float left, float right) {
        const float z = row[u];
        auto apart = [z, jump](float zn) { return (zn <= 0) | (std::fabs(zn - z) > jump); };
        const bool has_surface = !(z <= 0);  // as the scan's skip: NaN counts
        return static_cast<uint8_t>(
            has_surface & (apart(right) | apart(left) | apart(below[u]) | apart(above[u])));
      };
      out[0] = on_edge(0, row[0], row[std::min(1, w - 1)]);
      for (int u = 1; u + 1 < w; ++u) out[u] = on_edge(u, row[u - 1], row[u + 1]);
      if (w > 1) out[w - 1] = on_edge(w - 1, row[w - 2], row[w - 1]);
    }
    const int r = options_.width_px - 1;
    const uint64_t key = rng.NextU64();
    for (int v = 0; v < h; ++v) {
      float* row = &depth->at(0, v);
      const uint8_t* on_edge = &edge.at(0, v);
      for (int u = 0; u < w; ++u) {
        float& z = row[u];
        if (z <= 0) continue;
        bool near_edge = on_edge[u];
        for (int dv = -r; dv <= r && !near_edge; ++dv) {
          for (int du = -r; du <= r && !near_edge; ++du) {
            near_edge = edge.Contains(u + du, v + dv) && edge.at(u + du, v + dv);
          }
        }
        if (near_edge && CounterRng(key, static_cast<uint64_t>(v) * w + u).Bernoulli(p)) z = 0.0f;
      }
    }
  }

 private:
  EdgeDropoutOptions options_;
};

class Shadow : public DepthStage {
 public:
  explicit Shadow(const ShadowOptions& options) : options_(options) {}
  std::string Name() const override { return "shadow"; }

  void Apply(const SensorContext& context, Rng& rng, DepthImage* depth) const override {
    if (context.level <= 0) return;
    const int w = depth->width;
    const double fb = context.camera.fx * options_.baseline_m;
    const float inf = std::numeric_limits<float>::infinity();
    std::vector<double> up(w);
    std::vector<uint8_t> shadowed(w);
    std::vector<float> zbuf;
    for (int v = 0; v < depth->height; ++v) {
      float* row = &depth->at(0, v);
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int u = 0; u < w; ++u) {
        if (row[u] <= 0) continue;
        up[u] = u - fb / row[u];  // projector column lighting this pixel
        lo = std::min(lo, up[u]);
        hi = std::max(hi, up[u]);
      }
      if (!(lo <= hi)) continue;
      // Per-row projector z-buffer, one bin per projector column, bin b covering
      // [lo + b, lo + b + 1). Each pair of neighbouring pixels on one surface
      // fills the bins between their projector columns, interpolating depth.
      // x - lo >= 0 for every projector column of the row, where truncation
      // is floor without the libm call.
      const int bins = static_cast<int>(hi - lo) + 2;
      zbuf.assign(bins, inf);
      auto bin_of = [lo](double x) { return static_cast<int>(x - lo); };
      auto same_surface = [&](int a, int b) {
        return row[a] > 0 && row[b] > 0 && std::fabs(row[a] - row[b]) <= options_.jump_m;
      };
      for (int u = 0; u < w; ++u) {
        if (row[u] <= 0) continue;
        float& own = zbuf[bin_of(up[u])];
        own = std::min(own, row[u]);
        if (u + 1 < w && same_surface(u, u + 1)) {
          const double a = std::min(up[u], up[u + 1]), b = std::max(up[u], up[u + 1]);
          const double za = up[u] <= up[u + 1] ? row[u] : row[u + 1];
          const double zb = up[u] <= up[u + 1] ? row[u + 1] : row[u];
          for (int k = bin_of(a); k <= bin_of(b); ++k) {
            const double centre = std::clamp(lo + k + 0.5, a, b);
            const double t = b > a ? (centre - a) / (b - a) : 0.0;
            zbuf[k] = std::min(zbuf[k], static_cast<float>(za + t * (zb - za)));
          }
        }
      }
      for (int u = 0; u < w; ++u) {
        shadowed[u] = 0;
        if (row[u] <= 0) continue;
        // Slack for the pixel's own surface sampled half a bin away.
        double slope = 0;
        if (u > 0 && same_surface(u, u - 1)) slope = std::fabs(row[u] - row[u - 1]);
        if (u + 1 < w && same_surface(u, u + 1))
          slope = std::max<double>(slope, std::fabs(row[u] - row[u + 1]));
        shadowed[u] = zbuf[bin_of(up[u])] < row[u] - options_.tolerance_m - slope;
      }
      for (int u = 0; u < w; ++u) {
        if (shadowed[u]) row[u] = 0.0f;
      }
    }
  }

 private:
  ShadowOptions options_;
};

class RandomHoles : public DepthStage {
 public:
  explicit RandomHoles(const RandomHolesOptions& options) : options_(options) {}
  std::string Name() const override { return "holes"; }
  void Apply(const SensorContext& context, Rng& rng, DepthImage* depth) const override {
    if (context.level <= 0) return;
    const uint64_t pixel_key = rng.NextU64();
    const int count = SamplePoisson(rng, context.level * options_.mean_count);
    for (int i = 0; i < count; ++i) {
      const double cu = rng.Uniform(0, depth->width), cv = rng.Uniform(0, depth->height);
      const double r = rng.Uniform(options_.radius_min_px, options_.radius_max_px);
      const int r_int = static_cast<int>(std::ceil(r));
      for (int v = static_cast<int>(cv) - r_int; v <= static_cast<int>(cv) + r_int; ++v) {
        for (int u = static_cast<int>(cu) - r_int; u <= static_cast<int>(cu) + r_int; ++u) {
          const double du = u + 0.5 - cu, dv = v + 0.5 - cv;
          if (depth->Contains(u, v) && du * du + dv * dv <= r * r) depth->at(u, v) = 0.0f;
        }
      }
    }
    const double p = std::min(1.0, context.level * options_.pixel_prob);
    if (p <= 0) return;
    for (size_t i = 0; i < depth->data.size(); ++i) {
      float& z = depth->data[i];
      if (z > 0 && CounterRng(pixel_key, i).Bernoulli(p)) z = 0.0f;
    }
  }

 private:
  RandomHolesOptions options_;
};

// The smallest float >= x (x a finite double): for a float z, z < x exactly
// when z < FloatAtLeast(x), since no float lies in [x, FloatAtLeast(x)) but
// x itself.
float FloatAtLeast(double x) {
  if (x > std::numeric_limits<float>::max()) return std::numeric_limits<float>::infinity();
  if (x <= -std::numeric_limits<float>::max()) return -std::numeric_limits<float>::max();
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

class RangeClip : public DepthStage {
 public:
  explicit RangeClip(const RangeClipOptions& options)
      : lo_(FloatAtLeast(options.min_m)), hi_(-FloatAtLeast(-options.max_m)) {}
  std::string Name() const override { return "range_clip"; }
  // z < min_m || z > max_m, compared in float against the bounds rounded
  // outward (the same answer for every float, NaN kept), 4 pixels per step.
  void Apply(const SensorContext&, Rng&, DepthImage* depth) const override {
    float* z = depth->data.data();
    const size_t n = depth->data.size();
    size_t i = 0;
#ifdef __SSE2__
    const __m128 lo = _mm_set1_ps(lo_), hi = _mm_set1_ps(hi_);
    for (; i + 4 <= n; i += 4) {
      const __m128 v = _mm_loadu_ps(z + i);
      const __m128 out = _mm_or_ps(_mm_cmplt_ps(v, lo), _mm_cmpgt_ps(v, hi));
      _mm_storeu_ps(z + i, _mm_andnot_ps(out, v));
    }
#endif
    for (; i < n; ++i) {
      if (z[i] < lo_ || z[i] > hi_) z[i] = 0.0f;
    }
  }

 private:
  float lo_, hi_;  // float bounds equivalent to [min_m, max_m]
};

class Quantize : public DepthStage {
 public:
  explicit Quantize(const QuantizeOptions& options) : options_(options) {}
  std::string Name() const override { return "quantize"; }
  // z > 0: z = round(z / step) · step, in double as the scalar rule below; in
  // SSE2 4 pixels per step where every z / step + 0.5 fits an int32 (the
  // truncation SSE2 has), else those 4 by the rule.
  void Apply(const SensorContext&, Rng&, DepthImage* depth) const override {
    const double step = options_.step_m;
    float* z = depth->data.data();
    const size_t n = depth->data.size();
    auto rule = [step](float& x) {
      if (x > 0) x = static_cast<float>(static_cast<int64_t>(x / step + 0.5) * step);
    };
    size_t i = 0;
#ifdef __SSE2__
    const __m128d vstep = _mm_set1_pd(step), half = _mm_set1_pd(0.5);
    const __m128d int32_end = _mm_set1_pd(2147483648.0);
    for (; i + 4 <= n; i += 4) {
      const __m128 v = _mm_loadu_ps(z + i);
      const __m128d q0 = _mm_add_pd(_mm_div_pd(_mm_cvtps_pd(v), vstep), half);
      const __m128d q1 = _mm_add_pd(_mm_div_pd(_mm_cvtps_pd(_mm_movehl_ps(v, v)), vstep), half);
      const __m128 positive = _mm_cmpgt_ps(v, _mm_setzero_ps());
      const int fits = _mm_movemask_pd(_mm_cmplt_pd(q0, int32_end)) |
                       (_mm_movemask_pd(_mm_cmplt_pd(q1, int32_end)) << 2);
      if (_mm_movemask_ps(positive) & ~fits) {  // a pixel to round that int32 cannot hold
        for (size_t k = i; k < i + 4; ++k) rule(z[k]);
        continue;
      }
      const __m128d r0 = _mm_mul_pd(_mm_cvtepi32_pd(_mm_cvttpd_epi32(q0)), vstep);
      const __m128d r1 = _mm_mul_pd(_mm_cvtepi32_pd(_mm_cvttpd_epi32(q1)), vstep);
      const __m128 r = _mm_movelh_ps(_mm_cvtpd_ps(r0), _mm_cvtpd_ps(r1));
      _mm_storeu_ps(z + i, _mm_or_ps(_mm_and_ps(positive, r), _mm_andnot_ps(positive, v)));
    }
#endif
    for (; i < n; ++i) rule(z[i]);
  }

 private:
  QuantizeOptions options_;
};

void CheckProbability(const char* stage, const char* key, double p) {
  if (!(p >= 0 && p <= 1)) ThrowInputError("{}: {} must lie in [0, 1] (got {})", stage, key, p);
}

}  // namespace

double IncidenceDropoutProbability(const IncidenceDropoutOptions& options, double level,
                                   double theta) {
  const double base = std::max(0.0, 1.0 - std::cos(theta));
  return std::clamp(level * options.scale * std::pow(base, options.power), 0.0, 1.0);
}

void IncidenceDropoutOptions::Check() const {
  if (!(scale >= 0 && std::isfinite(scale)))
    ThrowInputError("incidence_dropout: scale must be finite and >= 0 (got {})", scale);
  if (!(power > 0 && std::isfinite(power)))
    ThrowInputError("incidence_dropout: power must be positive (got {})", power);
}

void EdgeDropoutOptions::Check() const {
  if (!(jump_m > 0)) ThrowInputError("edge_dropout: jump must be positive (got {})", jump_m);
  CheckProbability("edge_dropout", "prob", prob);
  if (width_px < 1 || width_px > 16)
    ThrowInputError("edge_dropout: width must lie in [1, 16] px (got {})", width_px);
}

void ShadowOptions::Check() const {
  if (!std::isfinite(baseline_m) || std::fabs(baseline_m) > 1.0)
    ThrowInputError("shadow: baseline must be finite and at most 1 m (got {})", baseline_m);
  if (!(tolerance_m >= 0)) ThrowInputError("shadow: tolerance must be >= 0 (got {})", tolerance_m);
  if (!(jump_m > 0)) ThrowInputError("shadow: jump must be positive (got {})", jump_m);
}

void RandomHolesOptions::Check() const {
  if (!(mean_count >= 0 && mean_count <= 1000))
    ThrowInputError("holes: count must lie in [0, 1000] (got {})", mean_count);
  if (!(radius_min_px > 0 && radius_min_px <= radius_max_px && radius_max_px <= 1000))
    ThrowInputError("holes: radius range must satisfy 0 < min <= max <= 1000 px (got [{}, {}])",
                    radius_min_px, radius_max_px);
  CheckProbability("holes", "pixel_prob", pixel_prob);
}

void RangeClipOptions::Check() const {
  if (!(min_m >= 0 && min_m < max_m && std::isfinite(max_m)))
    ThrowInputError("range_clip: need 0 <= min < max (got [{}, {}])", min_m, max_m);
}

void QuantizeOptions::Check() const {
  if (!(step_m > 0 && std::isfinite(step_m)))
    ThrowInputError("quantize: step must be positive (got {})", step_m);
}

std::unique_ptr<DepthStage> MakeIncidenceDropout(const IncidenceDropoutOptions& options) {
  options.Check();
  return std::make_unique<IncidenceDropout>(options);
}
std::unique_ptr<DepthStage> MakeEdgeDropout(const EdgeDropoutOptions& options) {
  options.Check();
  return std::make_unique<EdgeDropout>(options);
}
std::unique_ptr<DepthStage> MakeShadow(const ShadowOptions& options) {
  options.Check();
  return std::make_unique<Shadow>(options);
}
std::unique_ptr<DepthStage> MakeRandomHoles(const RandomHolesOptions& options) {
  options.Check();
  return std::make_unique<RandomHoles>(options);
}
std::unique_ptr<DepthStage> MakeRangeClip(const RangeClipOptions& options) {
  options.Check();
  return std::make_unique<RangeClip>(options);
}
std::unique_ptr<DepthStage> MakeQuantize(const QuantizeOptions& options) {
  options.Check();
  return std::make_unique<Quantize>(options);
}

}  // namespace rbpsim::scene
