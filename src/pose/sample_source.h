#pragma once
// Where training samples come from (torch-free, so src/app can implement it
// with the scene module without pose ever including scene or renderer headers;
// architecture.md "Data flow").
//
// A source is a deterministic stream: the k-th batch it hands out depends only
// on its construction arguments and on the state it was restored to, never on
// timing or thread count. The trainer stores State() with each checkpoint and
// calls Restore() on --resume, which is how a resumed run sees the same data as
// an uninterrupted one.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/object_sample.h"
#include "shapes/shape_instance.h"

namespace rbpsim::pose {

/// One training object: the observation with full ground truth, plus what
/// the A2 (laptop lid) augmentation needs to know about the instance.
struct TrainSample {
  /// points {n,3} (any n >= 1, camera frame, metres); `gt` must be set;
  /// `nocs` {n,3} in [0,1]^3, one row per point (rows outside the unit cube
  /// are points that do not belong to the object, e.g. mask bleed).
  ObjectSample object;
  /// Laptop articulation in the instance's NOCS frame (valid only for laptops).
  shapes::Articulation articulation;
  /// Points on the whole object surface, {M,3} centred NOCS (NOCS coordinate
  /// - 0.5), for the Chamfer loss of the deformed prior; empty = unknown (the
  /// Chamfer term is then skipped for this sample).
  Points3f model;
};

class SampleSource {
 public:
  virtual ~SampleSource() = default;
  /// Human-readable description for logs ("suite train (scenes/train.yaml)").
  virtual std::string Describe() const = 0;
  /// The next `count` samples of the stream. Thread-compatible: the trainer
  /// calls it from one (prefetch) thread at a time.
  virtual std::vector<TrainSample> Next(int count) = 0;
  /// Opaque position in the stream (e.g. the next frame index), and its inverse.
  virtual std::string State() const = 0;
  /// Throws InputError when `state` is not one State() could have produced.
  virtual void Restore(const std::string& state) = 0;
};

/// A fixed list of samples cycled in order (tests, overfitting, validation).
class VectorSampleSource : public SampleSource {
 public:
  explicit VectorSampleSource(std::vector<TrainSample> samples);
  std::string Describe() const override;
  std::vector<TrainSample> Next(int count) override;
  std::string State() const override;
  void Restore(const std::string& state) override;

 private:
  std::vector<TrainSample> samples_;
  int64_t cursor_ = 0;
};

}  // namespace rbpsim::pose
