#pragma once
// RBP-Pose training losses (Zhang et al., ECCV 2022, Eq. 1-6 and 9) on the
// outputs of PoseNet9D::Forward. Term definitions and released weights:
// shared/design/rbp_pose_reference.md §2.
//
// Eq. 9: L = λ1 L_pose + λ2 L_shape + λ3 L_SPRV + λ4 L_con, {λ} = {8, 10, 3, 1}.
// The released code weights every term separately; the relative weights here
// are those weights divided by the λ of their group, so the defaults give the
// released weights exactly (Rot1 8 = 8 · 1, Prop_pm 2 = 8 · 0.25, cd 20 = 10 · 2,
// recon_per_p 3 = 3 · 1, ...).
//
// Faces are ordered y+, x+, z+, x-, z-, y- (official FaceRecon). A y-symmetric
// sample (bottle, bowl, can, and a mug whose handle is not visible) uses only
// the y faces; a mug drops x± (official recon_loss.py).

#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

#include "pose/posenet.h"

namespace rbpsim::pose {

/// How the face (bounding-box voting) branch is supervised: the rows of the
/// paper's Tab. 3 ablation.
enum class FaceMode {
  kNone,  ///< E1: no DVPB-related branch
  kDvpb,  ///< E2 / E4: the decoder gets no hypotheses and regresses DVPB directly
  kSprv,  ///< E3 / E5-E7: SPRV (residual to the prior-guided hypotheses, Eq. 2-4)
};
FaceMode ParseFaceMode(const std::string& text);  ///< none | dvpb | sprv
std::string FaceModeName(FaceMode mode);

struct LossOptions {
  double lambda_pose = 8.0, lambda_shape = 10.0, lambda_sprv = 3.0, lambda_con = 1.0;  ///< Eq. 9
  double lambda0 = 0.01;  ///< Eq. 5 weight of the SPRV regulariser (paper Sec. 4)
  /// Weight of the log σ term of Eq. 5's data term (released balance_weight_uncertainty_shift;
  /// matters only when the network predicts the log-variance).
  double uncertainty_balance = 0.01;
  bool shape_losses = true;         ///< correspondence, Chamfer, entropy, deformation (both stages)
  FaceMode face = FaceMode::kNone;  ///< stage 1: kNone; stage 2: kSprv
  bool consistency = false;         ///< Eq. 6 (needs face != kNone)
  // Relative weights inside L_pose (released weight / 8).
  double w_rot = 1.0, w_rot_cos = 1.0, w_rot_ortho = 0.5, w_r_con = 0.125, w_tran = 1.0,
         w_size = 1.0, w_prop_pm = 0.25, w_prop_cano = 0.125, w_prop_sym = 0.125;
  // Relative weights inside L_shape (released weight / 10).
  double w_corr = 1.0, w_cd = 2.0, w_entropy = 1e-5, w_deform = 0.005;
  double w_mask = 1.0 / 3.0;    ///< recon_point_mask (released 1), inside L_SPRV
  int sym_corr_rotations = 30;  ///< y-symmetric NOCS correspondence: best of this many y rotations
  void Check() const;
};

/// Ground truth of a batch, camera frame, metres. All float32 except obj_id.
struct LossTargets {
  torch::Tensor points;      ///< [B, N, 3] the network input
  torch::Tensor R;           ///< [B, 3, 3] camera_from_object rotation (columns = object x, y, z)
  torch::Tensor t;           ///< [B, 3]
  torch::Tensor size;        ///< [B, 3] full metric size
  torch::Tensor mean_shape;  ///< [B, 3] category mean size (network input)
  torch::Tensor nocs;        ///< [B, N, 3] centred NOCS (coordinate − 0.5)
  torch::Tensor mask;        ///< [B, N] 1 = the point belongs to the object
  torch::Tensor model;       ///< [B, M', 3] centred NOCS model points
  torch::Tensor has_model;   ///< [B] 1 = model points known
  torch::Tensor y_sym;       ///< [B] 1 = y-symmetric sample (incl. mug without visible handle)
  torch::Tensor obj_id;      ///< [B] int64
};

/// Every weighted term of Eq. 9 by name (already multiplied by λ and its
/// relative weight) and their sum.
struct LossTerms {
  std::vector<std::pair<std::string, torch::Tensor>> terms;
  torch::Tensor total;
};

/// Needs out.nocs_pred / assign_mat / deform_field when shape_losses, and the
/// face outputs when face != kNone. `prior` [B, M, 3] is the shape prior the
/// network was given.
LossTerms ComputeLosses(const PoseNetOutputs& out, const LossTargets& gt,
                        const torch::Tensor& prior, const LossOptions& options);

/// Eq. 1: displacement vectors from every point to the six box faces,
/// D_{P,x+} = (s_x/2 − <r_x, P − t>) r_x, D_{P,x−} = (s_x/2 + <r_x, P − t>)(−r_x), ...
/// points [B, N, 3], R [B, 3, 3], t [B, 3], size [B, 3] → [B, N, 18] (faces y+, x+, z+, x−, z−,
/// y−).
torch::Tensor DvpbFromPose(const torch::Tensor& points, const torch::Tensor& R,
                           const torch::Tensor& t, const torch::Tensor& size);

/// Eq. 2-3: the prior-guided hypotheses L · D_{P^C} · r from predicted centred
/// NOCS [B, N, 3], the mean size [B, 3] (L = its diagonal) and the predicted
/// axes green (y) / red (x) [B, 3] → [B, N, 18]. (= FaceShiftFromDistance ∘ FaceDistanceFromNocs.)
torch::Tensor PriorHypotheses(const torch::Tensor& nocs, const torch::Tensor& mean_size,
                              const torch::Tensor& green, const torch::Tensor& red);

/// Eq. 4: SPRV ground truth R = D_gt − D_hyp.
inline torch::Tensor SprvTarget(const torch::Tensor& dvpb_gt, const torch::Tensor& hypotheses) {
  return dvpb_gt - hypotheses;
}

/// [B, 6] weight of each face per sample: y± always, x± unless y-symmetric or
/// mug, z± unless y-symmetric.
torch::Tensor FaceWeights(const torch::Tensor& y_sym, const torch::Tensor& obj_id);

/// A differentiable rotation from the two predicted axes: y = green, x =
/// red made orthogonal to y, z = x × y. [B, 3, 3], columns x, y, z.
torch::Tensor RotationFromGreenRed(const torch::Tensor& green, const torch::Tensor& red);

}  // namespace rbpsim::pose
