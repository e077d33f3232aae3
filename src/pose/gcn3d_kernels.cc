#include "pose/gcn3d_kernels.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace rbpsim::pose {
namespace {

// Unit offsets from point v to its K neighbours (F.normalize: x / max(|x|, 1e-12)).
void NeighborDirections(const GcnShape& shape, const float* vertices, const int64_t* neighbors,
                        int64_t row, float* dirs) {
  const int64_t b = row / shape.vertices;
  const float* base = vertices + b * shape.vertices * 3;
  const float* p = vertices + row * 3;
  const int64_t* nbr = neighbors + row * shape.neighbors;
  for (int k = 0; k < shape.neighbors; ++k) {
    const float* q = base + nbr[k] * 3;
    const float dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
    const float norm = std::max(std::sqrt(dx * dx + dy * dy + dz * dz), 1e-12f);
    dirs[3 * k + 0] = dx / norm;
    dirs[3 * k + 1] = dy / norm;
    dirs[3 * k + 2] = dz / norm;
  }
}

}  // namespace

void FusedSurface(const GcnShape& shape, const float* vertices, const int64_t* neighbors,
                  const float* directions, float* out, int64_t row_begin, int64_t row_end) {
  const int K = shape.neighbors, S = shape.supports, C = shape.channels;
  const int64_t SC = static_cast<int64_t>(S) * C;
  const float* ux = directions;
  const float* uy = directions + SC;
  const float* uz = directions + 2 * SC;
  std::vector<float> dirs(3 * K);
  std::vector<float> best(C);
  for (int64_t row = row_begin; row < row_end; ++row) {
    NeighborDirections(shape, vertices, neighbors, row, dirs.data());
    float* o = out + row * C;
    std::fill(o, o + C, 0.0f);
    for (int s = 0; s < S; ++s) {
      const int64_t off = static_cast<int64_t>(s) * C;
      std::fill(best.begin(), best.end(), -std::numeric_limits<float>::infinity());
      for (int k = 0; k < K; ++k) {
        const float dx = dirs[3 * k], dy = dirs[3 * k + 1], dz = dirs[3 * k + 2];
        for (int c = 0; c < C; ++c) {
          const float theta = std::max(dx * ux[off + c] + dy * uy[off + c] + dz * uz[off + c], 0.0f);
          best[c] = std::max(best[c], theta);
        }
      }
      for (int c = 0; c < C; ++c) o[c] += best[c];
    }
  }
}

void FusedConvSupport(const GcnShape& shape, const float* vertices, const int64_t* neighbors,
                      const float* directions, const float* features, float* out,
                      int64_t row_begin, int64_t row_end) {
  const int K = shape.neighbors, S = shape.supports, C = shape.channels;
  const int64_t SC = static_cast<int64_t>(S) * C;
  const int64_t stride = SC + C;  // one row of `features`
  const float* ux = directions;
  const float* uy = directions + SC;
  const float* uz = directions + 2 * SC;
  std::vector<float> dirs(3 * K);
  std::vector<float> best(C);
  for (int64_t row = row_begin; row < row_end; ++row) {
    NeighborDirections(shape, vertices, neighbors, row, dirs.data());
    const int64_t b = row / shape.vertices;
    const float* batch_features = features + b * shape.vertices * stride;
    const int64_t* nbr = neighbors + row * K;
    float* o = out + row * C;
    const float* centre = features + row * stride;
    std::copy(centre, centre + C, o);
    for (int s = 0; s < S; ++s) {
      const int64_t off = static_cast<int64_t>(s) * C;
      std::fill(best.begin(), best.end(), -std::numeric_limits<float>::infinity());
      for (int k = 0; k < K; ++k) {
        const float dx = dirs[3 * k], dy = dirs[3 * k + 1], dz = dirs[3 * k + 2];
        const float* f = batch_features + nbr[k] * stride + C + off;
        for (int c = 0; c < C; ++c) {
          const float theta = std::max(dx * ux[off + c] + dy * uy[off + c] + dz * uz[off + c], 0.0f);
          best[c] = std::max(best[c], theta * f[c]);
        }
      }
      for (int c = 0; c < C; ++c) o[c] += best[c];
    }
  }
}

}  // namespace rbpsim::pose
