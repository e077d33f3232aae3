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

#include <cstdint>

namespace rbpsim::pose {

struct GcnShape {
  int batch = 0;
  int vertices = 0;
  int neighbors = 0;  ///< K
  int supports = 0;   ///< S
  int channels = 0;   ///< C (kernel_num / out_channel)
};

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
