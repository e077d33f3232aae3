#include "pose/gcn3d_kernels.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace rbpsim::pose {
namespace {

// The inner loops run over channels c with every pointer restrict-qualified so
// the compiler vectorises them (the centre/neighbour rows never alias the output).
void SupportMax(int K, int C, const float* dirs, const float* __restrict ux,
                const float* __restrict uy, const float* __restrict uz, const float* const* rows,
                float* __restrict best) {
  for (int c = 0; c < C; ++c) best[c] = -std::numeric_limits<float>::infinity();
  for (int k = 0; k < K; ++k) {
    const float dx = dirs[3 * k], dy = dirs[3 * k + 1], dz = dirs[3 * k + 2];
    const float* __restrict f = rows ? rows[k] : nullptr;
    if (f) {
      for (int c = 0; c < C; ++c) {
        const float theta = std::max(dx * ux[c] + dy * uy[c] + dz * uz[c], 0.0f);
        best[c] = std::max(best[c], theta * f[c]);
      }
    } else {
      for (int c = 0; c < C; ++c) {
        const float theta = std::max(dx * ux[c] + dy * uy[c] + dz * uz[c], 0.0f);
        best[c] = std::max(best[c], theta);
      }
    }
  }
}

}  // namespace

void FusedSurface(const GcnShape& shape, const float* vertices, const int64_t* neighbors,
                  const float* directions, float* out, int64_t row_begin, int64_t row_end) {
  const int K = shape.neighbors, S = shape.supports, C = shape.channels;
  const int64_t SC = static_cast<int64_t>(S) * C;
  std::vector<float> dirs(3 * K);
  std::vector<float> best(C);
  for (int64_t row = row_begin; row < row_end; ++row) {
    NeighborDirections(shape, vertices, neighbors, row, dirs.data());
    float* __restrict o = out + row * C;
    std::fill(o, o + C, 0.0f);
    for (int s = 0; s < S; ++s) {
      const int64_t off = static_cast<int64_t>(s) * C;
      SupportMax(K, C, dirs.data(), directions + off, directions + SC + off,
                 directions + 2 * SC + off, nullptr, best.data());
      for (int c = 0; c < C; ++c) o[c] += best[c];
    }
  }
}

void FusedConvSupport(const GcnShape& shape, const float* vertices, const int64_t* neighbors,
                      const float* directions, const float* features, float* out, int64_t row_begin,
                      int64_t row_end) {
  const int K = shape.neighbors, S = shape.supports, C = shape.channels;
  const int64_t SC = static_cast<int64_t>(S) * C;
  const int64_t stride = SC + C;  // one row of `features`
  std::vector<float> dirs(3 * K);
  std::vector<float> best(C);
  std::vector<const float*> rows(K);
  for (int64_t row = row_begin; row < row_end; ++row) {
    NeighborDirections(shape, vertices, neighbors, row, dirs.data());
    const int64_t b = row / shape.vertices;
    const float* batch_features = features + b * shape.vertices * stride;
    const int64_t* nbr = neighbors + row * K;
    float* __restrict o = out + row * C;
    const float* centre = features + row * stride;
    std::copy(centre, centre + C, o);
    for (int s = 0; s < S; ++s) {
      const int64_t off = static_cast<int64_t>(s) * C;
      for (int k = 0; k < K; ++k) rows[k] = batch_features + nbr[k] * stride + C + off;
      SupportMax(K, C, dirs.data(), directions + off, directions + SC + off,
                 directions + 2 * SC + off, rows.data(), best.data());
      for (int c = 0; c < C; ++c) o[c] += best[c];
    }
  }
}

}  // namespace rbpsim::pose
