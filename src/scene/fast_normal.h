#pragma once
// Standard normal variates by the ziggurat method, about 4x cheaper than
// Box-Muller (no sin/cos/log on 98 % of draws): the sensor stages draw two
// normals per pixel per frame.
// [Reference] Marsaglia & Tsang, "The Ziggurat Method for Generating Random
// Variables", J. Statistical Software 5(8), 2000 (128 layers). The layer index
// and the value come from disjoint bits of one 64-bit draw, which avoids the
// correlation Doornik (2005) found in the 32-bit original.

#include "core/rng.h"

namespace rbpsim::scene {

/// One N(0, 1) draw; deterministic given the generator's state.
double FastNormal(Rng& rng);
double FastNormal(CounterRng& rng);

}  // namespace rbpsim::scene
