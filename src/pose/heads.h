#pragma once
// RBP-Pose heads with the official module names (rbp_pose_reference.md §1.2-1.4):
// PoseHead is RotHead (PoseR.py, 4 outputs: confidence + vector) and Pose_Ts
// (PoseTs.py, 6 outputs: residual T and residual size), which share one layout;
// FaceRecon is the SPRV face branch (FaceRecon.py). All convolutions are
// Conv1d with kernel 1 over [B, C, N] tensors.

#include <torch/torch.h>

#include "pose/net_config.h"

namespace rbpsim::pose {

class PoseHeadImpl : public torch::nn::Module {
 public:
  /// in → head[0] (bn1, ReLU) → head[1] (bn2, ReLU) → max over points →
  /// head[2] (bn3, ReLU) → dropout 0.2 → out.
  PoseHeadImpl(int in_channels, const std::array<int, 3>& head, int out_channels);
  /// x [B, in, N] → [B, out].
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Conv1d conv1{nullptr}, conv2{nullptr}, conv3{nullptr}, conv4{nullptr};
  torch::nn::BatchNorm1d bn1{nullptr}, bn2{nullptr}, bn3{nullptr};
  torch::nn::Dropout drop1{nullptr};
};
TORCH_MODULE(PoseHead);

class VoteHeadImpl : public torch::nn::Module {
 public:
  VoteHeadImpl(int in_channels, int hidden);
  /// feat [B, C, N], face_shift_prior [B, N, 3] → [B, N, 4] (3-d residual + log-variance).
  torch::Tensor forward(const torch::Tensor& feat, const torch::Tensor& face_shift_prior);
  torch::nn::Sequential layer{nullptr};
};
TORCH_MODULE(VoteHead);

struct FaceReconOutput {
  torch::Tensor recon;  ///< [B, N, 3] reconstructed points (centred frame)
  torch::Tensor
      face_shift_delta;  ///< [B, N, 18] residual to face_shift_prior, faces y+, x+, z+, x-, z-, y-
  torch::Tensor face_log_var;  ///< [B, N, 6]
  torch::Tensor mask;          ///< [B, N] point-validity confidence (sigmoid)
};

class FaceReconImpl : public torch::nn::Module {
 public:
  explicit FaceReconImpl(const NetConfig& config);
  /// feat [B, N, FeatDim + seman], global [B, GlobalDim], vertices (centred) [B, N, 3],
  /// face_shift_prior [B, N, 18].
  FaceReconOutput forward(const torch::Tensor& feat, const torch::Tensor& global,
                          const torch::Tensor& vertices, const torch::Tensor& face_shift_prior);

  torch::nn::Sequential conv1d_block{nullptr}, recon_head{nullptr}, face_decoder{nullptr},
      mask_head{nullptr};
  std::vector<VoteHead> vote_heads;  ///< registered as vote_head_1 .. vote_head_6
};
TORCH_MODULE(FaceRecon);

/// Conv1d(in, out, 1) with the official init (weights ~ N(0, 0.001), bias 0).
torch::nn::Conv1d PointConv(int in, int out);

}  // namespace rbpsim::pose
