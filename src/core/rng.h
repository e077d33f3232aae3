#pragma once
// Deterministic random numbers. Every random choice in rbpsim draws from an Rng
// derived from (suite seed, frame index, object index, ...) with Rng::Derive, so
// a frame is identical whatever the thread count, shard or order of work.
// The generator (xoshiro256**) and the distributions are implemented here rather
// than taken from <random>, whose distributions differ between standard libraries.

#include <cstdint>
#include <initializer_list>

namespace rbpsim {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0);

  /// An independent stream for (seed, keys...): Rng::Derive(seed, {frame, object}).
  static Rng Derive(uint64_t seed, std::initializer_list<uint64_t> keys);

  uint64_t NextU64();
  /// Uniform in [0, 1) with 53 random bits.
  double Uniform();
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [lo, hi], inclusive, without modulo bias.
  int64_t UniformInt(int64_t lo, int64_t hi);
  /// Normal(mean, stddev) by the Box-Muller transform.
  double Normal(double mean = 0.0, double stddev = 1.0);
  bool Bernoulli(double p) { return Uniform() < p; }

 private:
  uint64_t s_[4];
  bool has_spare_normal_ = false;
  double spare_normal_ = 0.0;
};

/// SplitMix64 finalizer: a good 64-bit mix, used to derive stream seeds.
uint64_t MixBits(uint64_t x);

}  // namespace rbpsim
