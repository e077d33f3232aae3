#include "scene/fast_normal.h"

#include <cmath>
#include <cstdint>

namespace rbpsim::scene {
namespace {

constexpr double kR = 3.442619855899;  // start of the tail
constexpr double kM1 = 2147483648.0;   // 2^31

struct ZigguratTables {
  uint32_t k[128];
  double w[128];
  double f[128];
  ZigguratTables() {
    const double v = 9.91256303526217e-3;  // area of each layer
    double dn = kR, tn = dn;
    const double q = v / std::exp(-0.5 * dn * dn);
    k[0] = static_cast<uint32_t>((dn / q) * kM1);
    k[1] = 0;
    w[0] = q / kM1;
    w[127] = dn / kM1;
    f[0] = 1.0;
    f[127] = std::exp(-0.5 * dn * dn);
    for (int i = 126; i >= 1; --i) {
      dn = std::sqrt(-2.0 * std::log(v / dn + std::exp(-0.5 * dn * dn)));
      k[i + 1] = static_cast<uint32_t>((dn / tn) * kM1);
      tn = dn;
      f[i] = std::exp(-0.5 * dn * dn);
      w[i] = dn / kM1;
    }
  }
};

const ZigguratTables& Tables() {
  static const ZigguratTables tables;
  return tables;
}

// Uniform in (0, 1): never 0, so log() is finite.
template <typename Generator>
double OpenUniform(Generator& rng) {
  return (static_cast<double>(rng.NextU64() >> 11) + 0.5) * 0x1.0p-53;
}

template <typename Generator>
double Ziggurat(Generator& rng) {
  const ZigguratTables& t = Tables();
  while (true) {
    const uint64_t bits = rng.NextU64();
    const int i = static_cast<int>(bits & 127);
    const int32_t hz = static_cast<int32_t>(bits >> 32);
    const uint32_t magnitude =
        hz < 0 ? static_cast<uint32_t>(-(int64_t)hz) : static_cast<uint32_t>(hz);
    const double x = hz * t.w[i];
    if (magnitude < t.k[i]) return x;  // inside the layer's rectangle: the common case
    if (i == 0) {
      // Tail beyond kR (Marsaglia's method).
      double tx, ty;
      do {
        tx = -std::log(OpenUniform(rng)) / kR;
        ty = -std::log(OpenUniform(rng));
      } while (ty + ty < tx * tx);
      return hz > 0 ? kR + tx : -kR - tx;
    }
    // The wedge between this layer and the one below.
    if (t.f[i] + OpenUniform(rng) * (t.f[i - 1] - t.f[i]) < std::exp(-0.5 * x * x)) return x;
  }
}

}  // namespace

double FastNormal(Rng& rng) { return Ziggurat(rng); }
double FastNormal(CounterRng& rng) { return Ziggurat(rng); }

}  // namespace rbpsim::scene
