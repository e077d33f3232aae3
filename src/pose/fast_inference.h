#pragma once
// The inference path of PoseNet9D (encoder + two rotation heads + T/s head),
// exact in arithmetic but reorganised for speed on a CPU:
//  * the 3D-GCN layers use the fused kernels (pose/gcn3d_kernels.h);
//  * batch norms are folded into the 1×1 convolutions (eval mode);
//  * the first layer of the three heads is one matrix product, split by input
//    block: feat_obs_fuse = [fm0, fm1, fm2∘nn1, fm3∘nn1, fm4∘nn2, one_hot, f_global, 0],
//    and a linear map commutes with the nearest-point gather, so the fm2/fm3
//    block is multiplied at the N/4 pooled points and fm4 at N/16 before the
//    gather, and one_hot, f_global and the zero semantic channels (constant over
//    points) fold into a per-object bias. This cuts the heads' first layer (the
//    bulk of the official cost) from N·1833·3·1024 to about (N·259 + N/4·512 +
//    N/16·512)·3·1024 multiply-adds;
//  * the prior is not encoded and no training-only branch runs.

#include <torch/torch.h>

#include <map>
#include <string>

#include "pose/posenet.h"

namespace rbpsim::pose {

/// Wall time per stage, milliseconds, accumulated over calls.
struct StageTimes {
  std::map<std::string, double> ms;
  void Add(const std::string& stage, double v) { ms[stage] += v; }
};

class FastPoseNet {
 public:
  /// Snapshots folded weights from `net` (construct again after its weights change).
  explicit FastPoseNet(PoseNet9D net);

  /// points [B, N, 3], obj_id [B] int64, mean_shape [B, 3]. Fills p_green_R,
  /// p_red_R, f_green_R, f_red_R, Pred_T, Pred_s, Pred_s_delta.
  PoseNetOutputs Infer(const torch::Tensor& points, const torch::Tensor& obj_id,
                       const torch::Tensor& mean_shape, const PoolSubsets& subsets,
                       StageTimes* times = nullptr);

 private:
  struct Tail {  // layers 2-4 of one head, BN folded, weights transposed for x·W
    torch::Tensor w2, b2, w3, b3, w4, b4;
  };
  PoseNet9D net_;
  int h1_ = 0;
  torch::Tensor w_level0_, w_level1_, w_level2_, w_onehot_, w_global_, b1_;
  Tail tails_[3];  // green, red, ts
};

}  // namespace rbpsim::pose
