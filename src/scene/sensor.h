#pragma once
// Depth-sensor models: composable, seeded stages that degrade a rendered depth
// image the way a structured-light sensor (Kinect v1, Structure Sensor: what
// REAL275 was captured with) would. Formulas: formats_and_sensors.md §3.
//
// A `level` (SensorContext::level) scales every stochastic magnitude, so one
// suite can sweep noise: stds are multiplied by level, probabilities and hole
// counts too (clipped at 1); disparity quantization and projector shadow apply
// when level > 0; the range clip and mm quantization always apply. level 0 is
// an ideal sensor that still reports in whole millimetres inside its range.
//
// Randomness: stage i of a model draws from Rng::Derive(seed, {frame,
// kSensorStream, i}), so a frame's noise depends on nothing but the suite seed
// and the frame index. Per-pixel draws come from CounterRng(key, pixel index)
// with the key drawn from that stream: a pixel's noise depends on its own
// index, not on how many draws the pixels before it made, so a change at one
// pixel (a silhouette moved by one pixel) changes the output only near it.

#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/rng.h"

namespace rbpsim::scene {

/// Stream key that separates sensor noise from every other use of a frame's seed.
inline constexpr uint64_t kSensorStream = 0x5e45'0001;

/// What a stage may look at besides the depth it degrades.
struct SensorContext {
  Camera camera;
  /// {H,W} float32 radians in [0, pi/2]: angle between the surface normal and
  /// the ray back to the camera. Null means 0 (fronto-parallel) everywhere.
  const Image<float>* incidence = nullptr;
  double level = 1.0;  ///< noise level multiplier, >= 0
  /// {H,W} the rendered depth before any stage, or null. Edge dropout finds
  /// discontinuities here, so noise and earlier dropouts cannot fake edges.
  const DepthImage* clean_depth = nullptr;

  /// Incidence angle at (u, v), 0 when unknown.
  float Incidence(int u, int v) const { return incidence ? incidence->at(u, v) : 0.0f; }
};

/// One degradation step. Stages are immutable and thread-safe; all state lives
/// in the Rng the caller passes.
class DepthStage {
 public:
  virtual ~DepthStage() = default;
  virtual std::string Name() const = 0;
  /// Degrades `depth` in place: {H,W} float32, z in metres, 0 = no measurement.
  virtual void Apply(const SensorContext& context, Rng& rng, DepthImage* depth) const = 0;
};

/// An ordered list of stages.
class SensorModel {
 public:
  // Copies share the (immutable) stages.
  void Add(std::unique_ptr<DepthStage> stage) { stages_.push_back(std::move(stage)); }
  size_t size() const { return stages_.size(); }
  const DepthStage& stage(size_t i) const { return *stages_[i]; }
  /// "kinect_noise+shadow+quantize", or "ideal" when empty.
  std::string Describe() const;

  /// Runs every stage in order on `depth` (must match context.camera's size).
  /// `stage_cpu_ms`, when given, gets each stage's process CPU ms added (it is
  /// resized to size()): `rbpsim bench`'s per-stage figures.
  void Apply(const SensorContext& context, uint64_t seed, uint64_t frame, DepthImage* depth,
             std::vector<double>* stage_cpu_ms = nullptr) const;

 private:
  std::vector<std::shared_ptr<const DepthStage>> stages_;
};

// ---------------------------------------------------------------------------
// Noise stages (sensor_noise.cc)

/// Additive N(0, (level·sigma)^2) on every valid pixel.
struct GaussianNoiseOptions {
  double sigma_m = 0.002;  ///< std of the depth error at level 1, metres
  void Check() const;
};
std::unique_ptr<DepthStage> MakeGaussianNoise(const GaussianNoiseOptions& options);

/// Nguyen, Izadi & Lovell 2012, "Modeling Kinect sensor noise for improved 3D
/// reconstruction and tracking" (3DIMPVT): axial sigma_z(z, theta) and lateral
/// sigma_L(theta). The lateral part resamples each pixel from a neighbour
/// displaced by N(0, sigma_L) px on each axis (nearest pixel), which jags edges
/// as a real sensor does and leaves flat interiors unchanged.
struct KinectNoiseOptions {
  bool axial = true;
  bool lateral = true;
  /// Incidence angles are clamped here: the angular term diverges at pi/2.
  double max_angle_rad = 1.45;
  void Check() const;
};
std::unique_ptr<DepthStage> MakeKinectNoise(const KinectNoiseOptions& options);

/// sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 m, plus 0.0001/sqrt(z) · theta^2/(pi/2 - theta)^2
/// for theta > 60 degrees (Nguyen et al. 2012, Eq. 5-6). z in metres, theta in radians.
double NguyenAxialSigma(double z, double theta);
/// sigma_L = 0.8 + 0.035 · theta/(pi/2 - theta) pixels (Nguyen et al. 2012, Eq. 4).
double NguyenLateralSigmaPx(double theta);

/// Barron & Malik 2013 / Handa et al. (ICL-NUIM) 2014: depth goes through the
/// disparity d = f·b/z, gets N(0, (level·sigma_px)^2) and is rounded to
/// 1/subpixel_steps px, then z = f·b/d. Far depths thus quantize coarsely.
struct DisparityQuantizationOptions {
  double baseline_m = 0.075;  ///< projector-camera baseline (Kinect v1)
  double focal_px = 0.0;      ///< 0 = the camera's fx
  double subpixel_steps = 8;  ///< disparity resolution is 1/steps px
  double sigma_px = 1.0 / 6;  ///< disparity noise std at level 1, px
  void Check() const;
};
std::unique_ptr<DepthStage> MakeDisparityQuantization(const DisparityQuantizationOptions& options);

// ---------------------------------------------------------------------------
// Dropout stages (sensor_dropout.cc)

/// Drops a pixel with p = min(1, level · scale · (1 - cos theta)^power): oblique
/// surfaces return too little projected pattern to match.
struct IncidenceDropoutOptions {
  double scale = 1.0;
  double power = 1.0;
  void Check() const;
};
std::unique_ptr<DepthStage> MakeIncidenceDropout(const IncidenceDropoutOptions& options);
/// The model's probability (for tests and docs).
double IncidenceDropoutProbability(const IncidenceDropoutOptions& options, double level,
                                   double theta);

/// Drops pixels within width_px of a depth discontinuity (a 4-neighbour that
/// differs by more than jump_m, or has no surface) with probability level·prob.
/// Discontinuities come from SensorContext::clean_depth when given.
struct EdgeDropoutOptions {
  double jump_m = 0.02;
  double prob = 0.5;
  int width_px = 1;
  void Check() const;
};
std::unique_ptr<DepthStage> MakeEdgeDropout(const EdgeDropoutOptions& options);

/// Projector shadow: the pattern comes from a projector offset by baseline_m
/// along +x of the camera frame (negative: -x), so surfaces that the projector
/// cannot see next to a foreground edge return nothing. Rows are epipolar
/// lines; a pixel at (u, z) lights from projector column u - f·b/z, and is
/// dropped when a point nearer the projector claims that column (a per-row
/// projector z-buffer that spans the gaps between neighbouring pixels).
struct ShadowOptions {
  double baseline_m = 0.075;
  double tolerance_m = 0.005;  ///< depth slack before a pixel counts as shadowed
  double jump_m = 0.02;        ///< neighbours further apart than this are not one surface
  void Check() const;
};
std::unique_ptr<DepthStage> MakeShadow(const ShadowOptions& options);

/// Random holes: Poisson(level·mean_count) discs of radius U[radius_min,
/// radius_max] px, plus independent pixel dropout with p = level·pixel_prob.
struct RandomHolesOptions {
  double mean_count = 2.0;
  double radius_min_px = 2.0;
  double radius_max_px = 10.0;
  double pixel_prob = 0.0;
  void Check() const;
};
std::unique_ptr<DepthStage> MakeRandomHoles(const RandomHolesOptions& options);

/// Zeroes depths outside [min_m, max_m] (a sensor's working range).
struct RangeClipOptions {
  double min_m = 0.4;
  double max_m = 4.0;
  void Check() const;
};
std::unique_ptr<DepthStage> MakeRangeClip(const RangeClipOptions& options);

/// Rounds to a multiple of step_m (1 mm: what a uint16 mm PNG stores).
struct QuantizeOptions {
  double step_m = 0.001;
  void Check() const;
};
std::unique_ptr<DepthStage> MakeQuantize(const QuantizeOptions& options);

/// The Kinect-v1-like default chain: shadow, edge dropout, kinect noise,
/// disparity quantization, incidence dropout (scale 1, power 3), holes, range clip
/// [range_min_m, 4 m], mm quantization.
SensorModel MakeKinectV1Model(double range_min_m = 0.25);

/// Poisson(mean) by inversion (Knuth); mean < 0 is treated as 0.
int SamplePoisson(Rng& rng, double mean);

}  // namespace rbpsim::scene
