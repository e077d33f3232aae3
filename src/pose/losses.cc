#include "pose/losses.h"

#include <cmath>

#include "core/error.h"

namespace rbpsim::pose {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;
constexpr double kPi = 3.14159265358979323846;

// Per-sample mean over valid points of x [B, N] (0 where a sample has none).
torch::Tensor MaskedMean(const torch::Tensor& x, const torch::Tensor& mask) {
  return (x * mask).sum(1) / mask.sum(1).clamp_min(1.0);
}

// Weighted mean over samples; 0 when all weights are 0.
torch::Tensor WeightedMean(const torch::Tensor& x, const torch::Tensor& w) {
  return (x * w).sum() / w.sum().clamp_min(1.0);
}

torch::Tensor Dot(const torch::Tensor& a, const torch::Tensor& b) { return (a * b).sum(-1); }

// Official smooth-L1 of the NOCS correspondence (threshold 0.03), summed over xyz: [..., 3] →
// [...].
torch::Tensor CorrSmoothL1(const torch::Tensor& diff) {
  const auto d = diff.abs();
  constexpr double thr = 0.03;
  return torch::where(d < thr, d * d / (2 * thr), d - thr / 2).sum(-1);
}

// Per-face sum over xyz of |a − b|, averaged over valid points: [B, N, 18] → [B, 6].
torch::Tensor FaceL1(const torch::Tensor& a, const torch::Tensor& b, const torch::Tensor& mask) {
  const int64_t B = a.size(0), N = a.size(1);
  const auto per_point = (a - b).abs().view({B, N, 6, 3}).sum(3);  // [B, N, 6]
  const auto m = mask.unsqueeze(2);
  return (per_point * m).sum(1) / m.sum(1).clamp_min(1.0);
}

// Eq. 5 data term as released (uncertainty_loss.py, laplacian_aleatoric_uncertainty_loss):
// √2 e^{−lv/2} Σ_xyz |a − b| + balance · lv/2 per point and face, lv = log σ², averaged over
// valid points: [B, N, 18] × [B, N, 6] → [B, 6]. With lv = 0 this is √2 · FaceL1.
torch::Tensor FaceLaplacian(const torch::Tensor& a, const torch::Tensor& b,
                            const torch::Tensor& mask, const torch::Tensor& log_var,
                            double balance) {
  const int64_t B = a.size(0), N = a.size(1);
  const auto l1 = (a - b).abs().view({B, N, 6, 3}).sum(3);  // [B, N, 6]
  const auto per_point = kSqrt2 * torch::exp(-0.5 * log_var) * l1 + balance * 0.5 * log_var;
  const auto m = mask.unsqueeze(2);
  return (per_point * m).sum(1) / m.sum(1).clamp_min(1.0);
}

// Reflections of points [B, N, 3] about the object's symmetry: y-symmetric
// samples rotate by π about the y axis through t ((−x, y, −z) in the object
// frame), laptops and mugs with a handle mirror z → −z.
torch::Tensor SymmetricImage(const torch::Tensor& points, const torch::Tensor& t,
                             const torch::Tensor& y_axis, const torch::Tensor& z_axis,
                             const torch::Tensor& y_sym) {
  const auto d = points - t.unsqueeze(1);
  const auto y = y_axis.unsqueeze(1), z = z_axis.unsqueeze(1);
  const auto rot_pi = 2 * Dot(d, y).unsqueeze(2) * y - d;  // π about y
  const auto mirror = d - 2 * Dot(d, z).unsqueeze(2) * z;  // z → −z
  const auto ys = y_sym.view({-1, 1, 1});
  return t.unsqueeze(1) + ys * rot_pi + (1 - ys) * mirror;
}

}  // namespace

FaceMode ParseFaceMode(const std::string& text) {
  if (text == "none") return FaceMode::kNone;
  if (text == "dvpb") return FaceMode::kDvpb;
  if (text == "sprv") return FaceMode::kSprv;
  ThrowInputError("unknown face mode \"{}\" (expected none, dvpb or sprv)", text);
}

std::string FaceModeName(FaceMode mode) {
  switch (mode) {
    case FaceMode::kNone:
      return "none";
    case FaceMode::kDvpb:
      return "dvpb";
    case FaceMode::kSprv:
      return "sprv";
  }
  return "?";
}

void LossOptions::Check() const {
  for (double w : {lambda_pose, lambda_shape, lambda_sprv, lambda_con, lambda0, w_rot, w_rot_cos,
                   w_rot_ortho, w_r_con, w_tran, w_size, w_prop_pm, w_prop_cano, w_prop_sym, w_corr,
                   w_cd, w_entropy, w_deform, w_mask}) {
    if (!(w >= 0.0) || !std::isfinite(w))
      ThrowInputError("loss weight {} must be finite and >= 0", w);
  }
  if (consistency && face == FaceMode::kNone) {
    ThrowInputError("the consistency loss (Eq. 6) needs the face branch (face mode dvpb or sprv)");
  }
  if (!(uncertainty_balance >= 0.0) || !std::isfinite(uncertainty_balance))
    ThrowInputError("uncertainty_balance {} must be finite and >= 0", uncertainty_balance);
  if (sym_corr_rotations < 1) ThrowInputError("sym_corr_rotations must be >= 1");
}

torch::Tensor DvpbFromPose(const torch::Tensor& points, const torch::Tensor& R,
                           const torch::Tensor& t, const torch::Tensor& size) {
  const auto d = points - t.unsqueeze(1);  // [B, N, 3]
  const auto rx = R.select(2, 0).unsqueeze(1), ry = R.select(2, 1).unsqueeze(1),
             rz = R.select(2, 2).unsqueeze(1);
  const auto half = (size / 2).unsqueeze(1);  // [B, 1, 3]
  const auto px = Dot(d, rx).unsqueeze(2), py = Dot(d, ry).unsqueeze(2),
             pz = Dot(d, rz).unsqueeze(2);
  const auto hx = half.slice(2, 0, 1), hy = half.slice(2, 1, 2), hz = half.slice(2, 2, 3);
  return torch::cat({(hy - py) * ry, (hx - px) * rx, (hz - pz) * rz, (hx + px) * (-rx),
                     (hz + pz) * (-rz), (hy + py) * (-ry)},
                    2);
}

torch::Tensor PriorHypotheses(const torch::Tensor& nocs, const torch::Tensor& mean_size,
                              const torch::Tensor& green, const torch::Tensor& red) {
  return FaceShiftFromDistance(FaceDistanceFromNocs(nocs, mean_size), green, red);
}

torch::Tensor FaceWeights(const torch::Tensor& y_sym, const torch::Tensor& obj_id) {
  const auto ns = 1 - y_sym;
  const auto not_mug = (obj_id != 5).to(y_sym.dtype());
  const auto one = torch::ones_like(y_sym);
  const auto x = ns * not_mug, z = ns;
  return torch::stack({one, x, z, x, z, one}, 1);
}

torch::Tensor RotationFromGreenRed(const torch::Tensor& green, const torch::Tensor& red) {
  const auto y = green / green.norm(2, {1}, true).clamp_min(1e-8);
  auto x = red - Dot(red, y).unsqueeze(1) * y;
  x = x / x.norm(2, {1}, true).clamp_min(1e-8);
  const auto z = torch::cross(x, y, 1);
  return torch::stack({x, y, z}, 2);
}

LossTerms ComputeLosses(const PoseNetOutputs& out, const LossTargets& gt,
                        const torch::Tensor& prior, const LossOptions& o) {
  LossTerms L;
  auto add = [&](const std::string& name, double weight, const torch::Tensor& value) {
    if (weight == 0.0) return;
    L.terms.emplace_back(name, weight * value);
  };
  const auto ys = gt.y_sym, ns = 1 - gt.y_sym;
  const auto g_y = gt.R.select(2, 1), g_x = gt.R.select(2, 0), g_z = gt.R.select(2, 2);
  const double lp = o.lambda_pose;

  // ---- L_pose: GPV-Pose terms (fs_net_loss.py, prop_loss.py).
  add("rot1", lp * o.w_rot, (out.p_green_R - g_y).abs().mean());
  add("rot2", lp * o.w_rot, WeightedMean((out.p_red_R - g_x).abs().mean(1), ns));
  add("rot1_cos", lp * o.w_rot_cos, (2 * (1 - Dot(out.p_green_R, g_y))).mean());
  add("rot2_cos", lp * o.w_rot_cos, WeightedMean(2 * (1 - Dot(out.p_red_R, g_x)), ns));
  add("rot_ortho", lp * o.w_rot_ortho, WeightedMean(Dot(out.p_green_R, out.p_red_R).abs(), ns));
  {
    const auto tg = torch::exp(-13.7 * (out.p_green_R - g_y).pow(2).sum(1)).detach();
    const auto tr = torch::exp(-13.7 * (out.p_red_R - g_x).pow(2).sum(1)).detach();
    add("r_con", lp * o.w_r_con,
        (out.f_green_R - tg).abs().mean() + WeightedMean((out.f_red_R - tr).abs(), ns));
  }
  add("tran", lp * o.w_tran, (out.Pred_T - gt.t).abs().mean());
  add("size", lp * o.w_size, (out.Pred_s_delta - (gt.size - gt.mean_shape)).abs().mean());
  {
    // Prop_pm: canonical points under the predicted vs the true pose; a
    // y-symmetric sample takes the true x axis (its own is arbitrary).
    const auto red = ys.unsqueeze(1) * g_x + ns.unsqueeze(1) * out.p_red_R;
    const auto Rp = RotationFromGreenRed(out.p_green_R, red);
    const auto cano_pred = torch::bmm(gt.points - out.Pred_T.unsqueeze(1), Rp);  // rows R^T (P − t)
    const auto cano_gt = torch::bmm(gt.points - gt.t.unsqueeze(1), gt.R);
    add("prop_pm", lp * o.w_prop_pm,
        MaskedMean((cano_pred - cano_gt).abs().mean(2), gt.mask).mean());
    // Prop_point_cano: the point's height along the predicted y (and x) axis.
    const auto d = gt.points - out.Pred_T.unsqueeze(1);
    const auto hy = (Dot(d, out.p_green_R.unsqueeze(1)) - cano_gt.select(2, 1)).abs();
    const auto hx = (Dot(d, out.p_red_R.unsqueeze(1)) - cano_gt.select(2, 0)).abs();
    add("prop_cano", lp * o.w_prop_cano,
        MaskedMean(hy, gt.mask).mean() + WeightedMean(MaskedMean(hx, gt.mask), ns));
    // Prop_sym (prop_loss.py, prop_sym_matching_loss; L1 = mean over points and xyz, summed
    // over the samples that have a reflection symmetry and divided by B):
    //   _recon: the face branch's Recon vs the true symmetric image of the points (a camera
    //           has none: Recon vs the points themselves);
    //   _rt:    the symmetric image under the predicted pose vs Recon.
    // Without the face branch (stage 1 here, which skips it) Recon is not available and _rt
    // compares the predicted image with the true one. A mug without a visible handle is
    // skipped, as released.
    const auto is_camera = (gt.obj_id == 2).to(ys.dtype());
    const auto is_mug = (gt.obj_id == 5).to(ys.dtype());
    const auto has_sym = (1 - is_camera) * (1 - is_mug * ys);
    const auto z_pred = torch::cross(out.p_red_R, out.p_green_R, 1);
    const auto img_pred = SymmetricImage(gt.points, out.Pred_T, out.p_green_R, z_pred, ys);
    const auto img_gt = SymmetricImage(gt.points, gt.t, g_y, g_z, ys);
    const auto per_sample = [&](const torch::Tensor& a, const torch::Tensor& b) {
      return MaskedMean((a - b).abs().mean(2), gt.mask);  // [B]
    };
    const double B = static_cast<double>(gt.points.size(0));
    if (out.recon.defined()) {
      const auto cam = (out.recon - gt.points).abs().mean({1, 2});  // all points, as released
      add("prop_sym_recon", lp * o.w_prop_sym,
          ((per_sample(out.recon, img_gt) * has_sym).sum() + (cam * is_camera).sum()) / B);
      add("prop_sym", lp * o.w_prop_sym, (per_sample(img_pred, out.recon) * has_sym).sum() / B);
    } else {
      add("prop_sym", lp * o.w_prop_sym, (per_sample(img_pred, img_gt) * has_sym).sum() / B);
    }
  }

  // ---- L_shape: SPD terms (shape_prior_loss.py).
  if (o.shape_losses) {
    RBPSIM_CHECK(out.nocs_pred.defined());
    const double ls = o.lambda_shape;
    // Correspondence; y-symmetric samples take the best of K rotations about y.
    const int K = o.sym_corr_rotations;
    const auto ang = torch::arange(K, gt.nocs.options()) * (2 * kPi / K);
    const auto c = torch::cos(ang), s = torch::sin(ang), zero = torch::zeros_like(ang),
               one = torch::ones_like(ang);
    const auto Ry = torch::stack({c, zero, s, zero, one, zero, -s, zero, c}, 1).view({K, 3, 3});
    const auto rotated = torch::einsum("kij,bnj->bkni", {Ry, gt.nocs});  // [B, K, N, 3]
    const auto per_rot =
        (CorrSmoothL1(out.nocs_pred.unsqueeze(1) - rotated) * gt.mask.unsqueeze(1)).sum(2) /
        gt.mask.sum(1, true).clamp_min(1.0);  // [B, K]
    const auto best = std::get<0>(per_rot.min(1));
    add("corr", ls * o.w_corr, (ys * best + ns * per_rot.select(1, 0)).mean());
    // Chamfer (squared distances, mean both ways) of the deformed prior vs the model.
    const auto shape = prior + out.deform_field;
    const auto d2 = (shape.pow(2).sum(2, true) + gt.model.pow(2).sum(2).unsqueeze(1) -
                     2 * torch::bmm(shape, gt.model.transpose(1, 2)))
                        .clamp_min(0.0);  // [B, M, M'] squared distances
    const auto cd = std::get<0>(d2.min(2)).mean(1) + std::get<0>(d2.min(1)).mean(1);
    add("cd", ls * o.w_cd, WeightedMean(cd, gt.has_model));
    const auto logA = torch::log_softmax(out.assign_mat, 2);
    add("entropy", ls * o.w_entropy, (-(logA.exp() * logA).sum(2)).mean());
    add("deform", ls * o.w_deform, out.deform_field.norm(2, {2}).mean());
  }

  // ---- L_SPRV (Eq. 4-5) or direct DVPB, and L_con (Eq. 6).
  if (o.face != FaceMode::kNone) {
    RBPSIM_CHECK(out.face_shift.defined());
    const auto fw = FaceWeights(ys, gt.obj_id);  // [B, 6]
    const auto dvpb_gt = DvpbFromPose(gt.points, gt.R, gt.t, gt.size);
    // SPRV: face_shift = hypotheses + predicted residual, so |R − R_gt| = |face_shift − D_gt|.
    const auto d_face = o.face == FaceMode::kSprv ? out.face_shift : out.face_shift_delta;
    const auto& lv = out.face_log_var;
    const auto data = FaceLaplacian(d_face, dvpb_gt, gt.mask, lv, o.uncertainty_balance);
    add("sprv_data", o.lambda_sprv, ((data * fw).sum(1) / 6).mean());
    if (o.face == FaceMode::kSprv) {
      // Eq. 5's regulariser keeps the residuals small; released as a plain L1 (no σ').
      const auto reg =
          FaceL1(out.face_shift_delta, torch::zeros_like(out.face_shift_delta), gt.mask);
      add("sprv_reg", o.lambda_sprv * o.lambda0, kSqrt2 * ((reg * fw).sum(1) / 6).mean());
    }
    add("point_mask", o.lambda_sprv * o.w_mask, (out.point_mask_conf - gt.mask).abs().mean());
    if (o.consistency) {
      const auto Rp = RotationFromGreenRed(out.p_green_R, out.p_red_R);
      const auto d_pose = DvpbFromPose(gt.points, Rp, out.Pred_T, out.Pred_s);
      // Eq. 6 as written: a plain L1 (the released 'Consistency' term is in no released stage).
      const auto con = FaceL1(d_pose, d_face, gt.mask);
      add("con", o.lambda_con, ((con * fw).sum(1) / 6).mean());
    }
  }

  RBPSIM_CHECK(!L.terms.empty());
  L.total = L.terms[0].second;
  for (size_t i = 1; i < L.terms.size(); ++i) L.total = L.total + L.terms[i].second;
  return L;
}

}  // namespace rbpsim::pose
