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
/// Inline: CounterRng calls it once per draw in the sensor stages' pixel loops.
inline uint64_t MixBits(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// Random numbers addressed by an index (a pixel, a grid node): the draws of
/// index i depend only on (key, i), never on how many draws other indices
/// made. A sensor stage that skips pixels without a surface, or draws
/// twice where a rejection sampler rejects, then cannot shift the noise of
/// every later pixel when one pixel changes (a moved silhouette, another
/// host's frame): a change stays where it happened (issue 19).
/// The draws of index i are numbers 256 i + 1, 256 i + 2, ... of the
/// SplitMix64 sequence of `key` (Steele, Lea & Flood 2014), so indices
/// using fewer than 256 draws each never share one.
class CounterRng {
 public:
  CounterRng(uint64_t key, uint64_t index) : counter_(key + index * (256 * kGolden)) {}
  uint64_t NextU64() {
    const uint64_t x = counter_;
    counter_ += kGolden;
    return MixBits(x);  // = the SplitMix64 output after x (MixBits adds kGolden)
  }
  /// Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  bool Bernoulli(double p) { return Uniform() < p; }

 private:
  static constexpr uint64_t kGolden = 0x9e3779b97f4a7c15ULL;
  uint64_t counter_;
};

}  // namespace rbpsim
