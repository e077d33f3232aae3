#pragma once
// Fused 3D-GCN inference kernels (plain C++ over float arrays, no autograd).
// The reference formulation (gcn3d.py, and pose/gcn3d.h ReferenceForward)
// materialises [B, V, K, S·C] tensors for the gather, the ReLU(cos) and the
// product before the max over neighbours; these kernels do gather → ReLU(cos)
// → weighting → max over neighbours → sum over supports in one pass per point,
// so nothing larger than the output is written.
//
// Shapes (row-major, contiguous):
//   vertices   [B, V, 3]
//   neighbors  [B, V, K] int64, indices into the same batch element's V points
//   directions [3, S·C] already normalised per column (F.normalize(dim=0))
// Rows are processed in [row_begin, row_end) of the flattened B·V range so that a
// caller can split the work over threads.

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace rbpsim::pose {

struct GcnShape {
  int batch = 0;
  int vertices = 0;
  int neighbors = 0;  ///< K
  int supports = 0;   ///< S
  int channels = 0;   ///< C (kernel_num / out_channel)
};

/// Unit offsets from point `row` (of the flattened B·V range) to its K neighbours,
/// dirs [K, 3] (F.normalize: x / max(|x|, 1e-12)); `norms` [K] (optional) gets |x|.
/// Shared by the inference and training kernels so both see the same directions.
template <typename T>
void NeighborDirections(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                        int64_t row, T* dirs, T* norms = nullptr) {
  const int64_t b = row / shape.vertices;
  const T* base = vertices + b * shape.vertices * 3;
  const T* p = vertices + row * 3;
  const int64_t* nbr = neighbors + row * shape.neighbors;
  for (int k = 0; k < shape.neighbors; ++k) {
    const T* q = base + nbr[k] * 3;
    const T dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
    const T length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const T norm = std::max(length, T(1e-12));
    dirs[3 * k + 0] = dx / norm;
    dirs[3 * k + 1] = dy / norm;
    dirs[3 * k + 2] = dz / norm;
    if (norms) norms[k] = length;
  }
}

/// Conv_surface: out[b,v,c] = Σ_s max_k ReLU(<dir(v,k), u_{s,c}>), out [B, V, C].
void FusedSurface(const GcnShape& shape, const float* vertices, const int64_t* neighbors,
                  const float* directions, float* out, int64_t row_begin, int64_t row_end);

/// Conv_layer after the linear map: `features` [B, V, (S+1)·C] = X·W + b, whose
/// first C columns are the centre term. out[b,v,c] = features[b,v,c] +
/// Σ_s max_k ReLU(<dir(v,k), u_{s,c}>) · features[b, nbr(v,k), C + s·C + c], out [B, V, C].
void FusedConvSupport(const GcnShape& shape, const float* vertices, const int64_t* neighbors,
                      const float* directions, const float* features, float* out, int64_t row_begin,
                      int64_t row_end);

}  // namespace rbpsim::pose
