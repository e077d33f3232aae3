#pragma once
// PoseNet9D (official network/fs_net_repo/PoseNet9D.py) with the official
// module names, so `named_parameters()` / `named_buffers()` give the keys of
// rbp_pose_state_dict_keys.txt without the "posenet." prefix.
//
// Forward() is the reference (autograd) path; it returns everything training
// needs and computes the shape-prior and face branches only when asked.
// FastPoseNet (pose/fast_inference.h) is the inference path.

#include <torch/torch.h>

#include <vector>

#include "core/rng.h"
#include "pose/gcn3d.h"
#include "pose/heads.h"
#include "pose/net_config.h"
#include "pose/pool_subset.h"

namespace rbpsim::pose {

struct PoseNetInputs {
  torch::Tensor points;       ///< [B, N, 3] observed points, metres, camera frame
  torch::Tensor obj_id;       ///< [B] int64 category ids 0-5
  torch::Tensor mean_shape;   ///< [B, 3] category mean size, metres
  torch::Tensor prior;        ///< [B, M, 3] shape prior (NOCS); needed by the prior / face branches
  PoolSubsets obs_subsets;    ///< pooling subsets for the observation encoder
  PoolSubsets prior_subsets;  ///< and for the prior encoder
};

struct ForwardOptions {
  bool prior_branch = false;  ///< assignment / deformation / nocs_pred (training, or NOCS output)
  bool face_branch = false;   ///< SPRV face reconstruction (training); implies prior_branch
  /// Feed the prior-guided DVPB hypotheses (Eq. 2-3) to the vote heads, which then
  /// regress SPRV (face_shift = hypotheses + residual). false: the paper's Tab. 3 "DVPB"
  /// rows (E2, E4): the vote heads get zeros instead and their output is DVPB itself.
  bool face_hypotheses = true;
  /// Keep the vote heads' 4th channel as the Laplacian log-variance of Eq. 5; the
  /// released code zeroes it (predict_uncertainty = 0).
  bool predict_uncertainty = false;
  bool fused = false;  ///< fused 3D-GCN kernels (no autograd through the encoder)
  /// Fused 3D-GCN kernels with hand-written backward (pose/gcn3d_autograd.h): the
  /// reference modules' values and gradients, several times faster (the trainer's default).
  bool fused_grad = false;
};

/// Official output names. Tensors not computed are undefined.
struct PoseNetOutputs {
  torch::Tensor p_green_R, p_red_R;  ///< [B, 3] unit y / x axis estimates
  torch::Tensor f_green_R, f_red_R;  ///< [B] confidences (sigmoid)
  torch::Tensor Pred_T;              ///< [B, 3] translation, metres, camera frame
  torch::Tensor Pred_s;              ///< [B, 3] full size, metres
  torch::Tensor Pred_s_delta;        ///< [B, 3] residual to the mean size
  torch::Tensor feat_obs;            ///< [B, N, FeatDim] per-point encoder features
  torch::Tensor global_obs;          ///< [B, GlobalDim]
  // Prior branch.
  torch::Tensor assign_mat;    ///< [B, N, M] logits (softmax over M gives A)
  torch::Tensor deform_field;  ///< [B, M, 3]
  torch::Tensor nocs_pred;     ///< [B, N, 3] = softmax(A) (prior + D), centred NOCS
  // Face branch.
  torch::Tensor recon;             ///< [B, N, 3] + point mean
  torch::Tensor face_shift;        ///< [B, N, 18] = delta + prior
  torch::Tensor face_shift_delta;  ///< [B, N, 18]
  torch::Tensor face_shift_prior;  ///< [B, N, 18], zero unless face_hypotheses
  torch::Tensor face_log_var;      ///< [B, N, 6], zero unless predict_uncertainty
  torch::Tensor point_mask_conf;   ///< [B, N]
};

class PoseNet9DImpl : public torch::nn::Module {
 public:
  explicit PoseNet9DImpl(const NetConfig& config);
  PoseNetOutputs Forward(const PoseNetInputs& in, const ForwardOptions& options);

  NetConfig config;
  PoseHead rot_green{nullptr}, rot_red{nullptr};
  FaceRecon face_recon{nullptr};
  PoseHead ts{nullptr};
  PclEncoder pcl_encoder_obs{nullptr};
  torch::nn::Sequential assignment{nullptr}, deformation{nullptr};
};
TORCH_MODULE(PoseNet9D);

/// Pooling subsets for a batch of point sets of size n: one Rng per batch
/// element (`rngs`, used only by PoolMode::kRandom; size B).
PoolSubsets MakePoolSubsets(const NetConfig& config, int n, PoolMode mode, std::vector<Rng>& rngs);

/// get_face_dis_from_nocs: distances to the 6 faces (y+, x+, z+, x-, z-, y-), [B, N, 6].
torch::Tensor FaceDistanceFromNocs(const torch::Tensor& nocs, const torch::Tensor& size);
/// get_face_shift_from_dis (use_rectify_normal = 0): [B, N, 18].
torch::Tensor FaceShiftFromDistance(const torch::Tensor& face_dis, const torch::Tensor& green,
                                    const torch::Tensor& red);

}  // namespace rbpsim::pose
