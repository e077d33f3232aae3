#pragma once
// The fused 3D-GCN training kernels (pose/gcn3d_grad_kernels.h) as autograd
// functions: forward = the inference kernel plus the arg-max over neighbours,
// backward = the gradient through the winning neighbour only (first-order;
// no double backward). float or double tensors, CPU.
//
// They compute what autograd computes through the reference modules in
// pose/gcn3d.h (tests/pose/gcn3d_grad_test.cc checks values and gradients).

#include <torch/torch.h>

namespace rbpsim::pose {

/// Conv_surface: Σ_s max_k ReLU(<dir_k, u_s,c>). neighbors [B, V, K] int64,
/// vertices [B, V, 3], support [3, S·C] (normalised directions) → [B, V, C].
torch::Tensor FusedSurfaceGrad(const torch::Tensor& neighbors, const torch::Tensor& vertices,
                               const torch::Tensor& support, int64_t channels);

/// Conv_layer after its linear map: linear [B, V, (S+1)·C] = X·W + b →
/// centre + Σ_s max_k ReLU(cos) · linear[nbr, support block] [B, V, C].
torch::Tensor FusedConvSupportGrad(const torch::Tensor& neighbors, const torch::Tensor& vertices,
                                   const torch::Tensor& support, const torch::Tensor& linear);

/// Pool_layer's features: max over the first k columns of `neighbors` [B, V, ≥k]
/// at the rows `subset` [B, P] of features [B, V, C] → [B, P, C].
torch::Tensor FusedPoolGrad(const torch::Tensor& features, const torch::Tensor& neighbors,
                            const torch::Tensor& subset, int64_t k);

}  // namespace rbpsim::pose
