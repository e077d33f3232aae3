#pragma once
// Exact Euclidean distance transform of a binary grid.
// [Reference] Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled
// Functions", Theory of Computing 8 (2012): separable lower envelope of parabolas.

#include <cstdint>
#include <vector>

namespace rbpsim::scene {

/// Squared distance (pixels²) from each cell of a {height,width} row-major grid
/// to the nearest cell where `feature` is non-zero; a large value (1e20) when
/// there is none. Distances are between pixel centres.
std::vector<float> SquaredDistanceTransform(const std::vector<uint8_t>& feature, int width,
                                            int height);

}  // namespace rbpsim::scene
