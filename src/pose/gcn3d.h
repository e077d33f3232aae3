#pragma once
// 3D-GCN layers (Lin et al., "Convolution in the Cloud: Learning Deformable
// Kernels in 3D Graph Convolution Networks for Point Cloud Analysis", CVPR 2020)
// as vendored by FS-Net / GPV-Pose / RBP-Pose (network/fs_net_repo/gcn3d.py),
// and the RBP-Pose point encoder (pcl_encoder.py, rbp_pose_reference.md §1.1).
//
// Every layer has three paths: the reference path, a line-by-line tensor port of
// the official code that autograd can train; a fused inference path
// (pose/gcn3d_kernels.h) used under NoGradGuard; and the fused training path
// (pose/gcn3d_autograd.h: the same kernel plus saved arg-max indices and a
// hand-written backward), which the trainer uses. Tests check they agree.
//
// Shapes: vertices [B, V, 3] float; neighbour indices [B, V, K] int64; features
// [B, V, C] float (points-major, as in the official code).

#include <torch/torch.h>

#include "pose/net_config.h"

namespace rbpsim::pose {

/// Which implementation of the 3D-GCN layers the encoder runs.
enum class GcnPath {
  kReference,  ///< tensor port of gcn3d.py, autograd through every op
  kInference,  ///< fused kernels, no autograd (NoGradGuard)
  kTrain,      ///< fused kernels with a hand-written backward (autograd Functions)
};

/// get_neighbor_index: the k nearest neighbours of each point, self excluded
/// (the k+1 smallest squared distances, first dropped). [B, V, k] int64.
torch::Tensor NeighborIndex(const torch::Tensor& vertices, int k);
/// get_nearest_index: for each target point the nearest source point. [B, V1] int64.
torch::Tensor NearestIndex(const torch::Tensor& target, const torch::Tensor& source);
/// indexing_neighbor: out[b, v, k, :] = tensor[b, index[b, v, k], :]. index [B, V, K] → [B, V, K,
/// C].
torch::Tensor IndexPoints(const torch::Tensor& tensor, const torch::Tensor& index);
/// Rows of a [B, V, C] tensor picked per batch element: index [B, V1] → [B, V1, C].
torch::Tensor GatherRows(const torch::Tensor& tensor, const torch::Tensor& index);

class ConvSurfaceImpl : public torch::nn::Module {
 public:
  ConvSurfaceImpl(int kernel_num, int support_num);
  /// Reference path (autograd). → [B, V, kernel_num].
  torch::Tensor forward(const torch::Tensor& neighbors, const torch::Tensor& vertices);
  /// Fused inference kernel; same result, no autograd.
  torch::Tensor ForwardFused(const torch::Tensor& neighbors, const torch::Tensor& vertices);
  /// Fused kernel with a hand-written backward; same result and gradients as forward().
  torch::Tensor ForwardTrain(const torch::Tensor& neighbors, const torch::Tensor& vertices);

  int kernel_num, support_num;
  torch::Tensor directions;  ///< [3, S·kernel_num], official key "directions"
};
TORCH_MODULE(ConvSurface);

class ConvLayerImpl : public torch::nn::Module {
 public:
  ConvLayerImpl(int in_channel, int out_channel, int support_num);
  /// Reference path (autograd). features [B, V, in] → [B, V, out].
  torch::Tensor forward(const torch::Tensor& neighbors, const torch::Tensor& vertices,
                        const torch::Tensor& features);
  torch::Tensor ForwardFused(const torch::Tensor& neighbors, const torch::Tensor& vertices,
                             const torch::Tensor& features);
  torch::Tensor ForwardTrain(const torch::Tensor& neighbors, const torch::Tensor& vertices,
                             const torch::Tensor& features);

  int in_channel, out_channel, support_num;
  torch::Tensor weights;     ///< [in, (S+1)·out]
  torch::Tensor bias;        ///< [(S+1)·out]
  torch::Tensor directions;  ///< [3, S·out]
};
TORCH_MODULE(ConvLayer);

/// Pool_layer: max of each point's features over its `neighbor_num` nearest
/// neighbours (self excluded), then the rows `subset` [B, V/rate] int64 (one
/// subset per batch element; the official code shares one across the batch).
struct Pooled {
  torch::Tensor vertices;  ///< [B, V/rate, 3]
  torch::Tensor features;  ///< [B, V/rate, C]
};
/// `sorted_knn` (optional): the same points' NeighborIndex with at least
/// `neighbor_num` columns, whose first columns are then reused (topk is sorted).
/// `fused`: the max at the subset rows only, by the fused kernel (autograd-capable).
Pooled PoolLayer(const torch::Tensor& vertices, const torch::Tensor& features,
                 const torch::Tensor& subset, int neighbor_num,
                 const torch::Tensor& sorted_knn = torch::Tensor(), bool fused = false);

/// Everything the encoder computes, before and after the official fusion.
struct EncoderLevels {
  torch::Tensor fm0, fm1;            ///< [B, N, e0], [B, N, e1] at the input points
  torch::Tensor fm2, fm3;            ///< [B, N/4, e2], [B, N/4, e3] at pool-1 points
  torch::Tensor fm4;                 ///< [B, N/16, e4] at pool-2 points
  torch::Tensor nearest1, nearest2;  ///< [B, N] nearest pool-1 / pool-2 point of each input point
  torch::Tensor one_hot;             ///< [B, 6]
  torch::Tensor global;              ///< f_global = max over points of fm4, [B, e4]
};

/// Which points each Pool_layer keeps: [B, N/4] and [B, N/16] int64 row indices.
struct PoolSubsets {
  torch::Tensor level1, level2;
};

class PclEncoderImpl : public torch::nn::Module {
 public:
  explicit PclEncoderImpl(const NetConfig& config);
  /// vertices [B, N, 3] (the official code centres observations first), obj_id [B] int64.
  /// `path` selects the layers' implementation (all give the same values).
  EncoderLevels Encode(const torch::Tensor& vertices, const torch::Tensor& obj_id,
                       const PoolSubsets& subsets, GcnPath path);
  /// The official fusion: feat = cat[fm0, fm1, fm2, fm3, fm4 (nearest pooled point), one_hot]
  /// [B, N, FeatDim()].
  static torch::Tensor Fuse(const EncoderLevels& levels);

  NetConfig config;
  ConvSurface conv_0{nullptr};
  ConvLayer conv_1{nullptr}, conv_2{nullptr}, conv_3{nullptr}, conv_4{nullptr};
  torch::nn::BatchNorm1d bn1{nullptr}, bn2{nullptr}, bn3{nullptr};
};
TORCH_MODULE(PclEncoder);

}  // namespace rbpsim::pose
