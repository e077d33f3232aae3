#pragma once
// Fused 3D-GCN training kernels (torch-free): the inference kernels' forward
// (pose/gcn3d_kernels.h) that also records, for every output (point, support,
// channel), which neighbour won the max; and the backward that routes the
// gradient through that neighbour only. This is what autograd computes through
// the reference formulation (gather → ReLU(cos) → product → max over K → sum
// over S), without its [B, V, K, S·C] intermediates.
//
// Ties in the max: the first neighbour (lowest k) with the maximal value wins,
// as torch.max(dim) does on CPU; tests check the winner against autograd on
// exact ties (duplicated points).
//
// Shapes as in gcn3d_kernels.h (row-major, contiguous); `argmax` is
// [B·V, S·C] uint8 (K ≤ 255). T = float (training) or double (gradient checks).

#include <cstdint>

#include "pose/gcn3d_kernels.h"

namespace rbpsim::pose {

/// Largest K the uint8 arg-max indices hold.
constexpr int kMaxFusedNeighbors = 255;

/// Conv_surface forward over rows [row_begin, row_end): out [B·V, C] and argmax.
template <typename T>
void SurfaceForwardArgmax(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                          const T* directions, T* out, uint8_t* argmax, int64_t row_begin,
                          int64_t row_end);

/// Conv_layer support part forward: `features` [B·V, (S+1)·C] = X·W + b;
/// out [B·V, C] = centre + Σ_s max_k ReLU(cos) · features[nbr, C + s·C + c].
template <typename T>
void ConvSupportForwardArgmax(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                              const T* directions, const T* features, T* out, uint8_t* argmax,
                              int64_t row_begin, int64_t row_end);

/// Gradients of one batch element `b` (its rows only touch its own rows, so
/// batch elements can run in parallel). Accumulates (+=) into:
///   grad_directions [3, S·C] (this element's share; the caller sums them),
///   grad_vertices   [B·V, 3] (may be null: not needed),
///   grad_features   [B·V, (S+1)·C] (ConvSupport only).
/// `grad_out` [B·V, C].
template <typename T>
void SurfaceBackward(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                     const T* directions, const uint8_t* argmax, const T* grad_out, int64_t b,
                     T* grad_directions, T* grad_vertices);

template <typename T>
void ConvSupportBackward(const GcnShape& shape, const T* vertices, const int64_t* neighbors,
                         const T* directions, const T* features, const uint8_t* argmax,
                         const T* grad_out, int64_t b, T* grad_directions, T* grad_vertices,
                         T* grad_features);

/// Pool_layer: out[b, i, c] = max_k features[b, nbr(subset_i, k), c] over the
/// first `shape.neighbors` columns of `neighbors` (row stride `nbr_stride`),
/// for the rows subset [B, P]; `winner` [B·P, C] gets the winning row (within b).
template <typename T>
void PoolForwardArgmax(const GcnShape& shape, int nbr_stride, const int64_t* neighbors,
                       const int64_t* subset, int pooled, const T* features, T* out,
                       int32_t* winner, int64_t b);
/// grad_features[b, winner, c] += grad_out[b, i, c] for batch element b.
template <typename T>
void PoolBackward(const GcnShape& shape, int pooled, const int32_t* winner, const T* grad_out,
                  int64_t b, T* grad_features);

}  // namespace rbpsim::pose
