#include "pose/posenet.h"

#include <string>

#include "core/error.h"

namespace rbpsim::pose {
namespace nn = torch::nn;

torch::nn::Conv1d PointConv(int in, int out) {
  nn::Conv1d conv(nn::Conv1dOptions(in, out, 1));
  torch::NoGradGuard no_grad;
  conv->weight.normal_(0.0, 0.001);  // mmcv normal_init(std=0.001), as PoseR.py / PoseTs.py
  conv->bias.zero_();
  return conv;
}

PoseHeadImpl::PoseHeadImpl(int in_channels, const std::array<int, 3>& head, int out_channels) {
  conv1 = register_module("conv1", PointConv(in_channels, head[0]));
  conv2 = register_module("conv2", PointConv(head[0], head[1]));
  conv3 = register_module("conv3", PointConv(head[1], head[2]));
  conv4 = register_module("conv4", PointConv(head[2], out_channels));
  drop1 = register_module("drop1", nn::Dropout(0.2));
  bn1 = register_module("bn1", nn::BatchNorm1d(head[0]));
  bn2 = register_module("bn2", nn::BatchNorm1d(head[1]));
  bn3 = register_module("bn3", nn::BatchNorm1d(head[2]));
}

torch::Tensor PoseHeadImpl::forward(const torch::Tensor& input) {
  auto x = torch::relu(bn1(conv1(input)));
  x = torch::relu(bn2(conv2(x)));
  x = std::get<0>(torch::max(x, 2, /*keepdim=*/true));
  x = torch::relu(bn3(conv3(x)));
  x = drop1(x);
  return conv4(x).squeeze(2);
}

namespace {

// Conv1d → BatchNorm1d → ReLU blocks, then an optional final Conv1d: the
// official nn.Sequential layouts, so indices (0, 1, 3, 4, ...) match its keys.
nn::Sequential ConvBnReluStack(const std::vector<int>& widths, int final_out) {
  nn::Sequential seq;
  for (size_t i = 0; i + 1 < widths.size(); ++i) {
    seq->push_back(PointConv(widths[i], widths[i + 1]));
    seq->push_back(nn::BatchNorm1d(widths[i + 1]));
    seq->push_back(nn::ReLU(nn::ReLUOptions(true)));
  }
  if (final_out > 0) seq->push_back(PointConv(widths.back(), final_out));
  return seq;
}

// assignment / deformation: Conv1d, ReLU, Conv1d, ReLU, Conv1d (no BN, default init).
nn::Sequential PriorMlp(int in, const std::array<int, 2>& hidden, int out) {
  nn::Sequential seq;
  seq->push_back(nn::Conv1d(nn::Conv1dOptions(in, hidden[0], 1)));
  seq->push_back(nn::ReLU());
  seq->push_back(nn::Conv1d(nn::Conv1dOptions(hidden[0], hidden[1], 1)));
  seq->push_back(nn::ReLU());
  seq->push_back(nn::Conv1d(nn::Conv1dOptions(hidden[1], out, 1)));
  return seq;
}

// x [B, N, C] repeated along points: [B, C] → [B, N, C].
torch::Tensor RepeatPoints(const torch::Tensor& g, int64_t n) {
  return g.unsqueeze(1).expand({-1, n, -1});
}

}  // namespace

VoteHeadImpl::VoteHeadImpl(int in_channels, int hidden) {
  layer = register_module("layer", ConvBnReluStack({in_channels + 3, hidden}, 4));
}

torch::Tensor VoteHeadImpl::forward(const torch::Tensor& feat,
                                    const torch::Tensor& face_shift_prior) {
  return layer->forward(torch::cat({feat, face_shift_prior.permute({0, 2, 1})}, 1))
      .permute({0, 2, 1});
}

FaceReconImpl::FaceReconImpl(const NetConfig& c) {
  const auto& fb = c.face_block;
  const auto& fd = c.face_decoder;
  conv1d_block = register_module(
      "conv1d_block", ConvBnReluStack({c.FeatDim() + c.seman_channels, fb[0], fb[1], fb[2]}, 0));
  recon_head = register_module("recon_head", ConvBnReluStack({fb[2], c.face_hidden}, 3));
  face_decoder = register_module("face_decoder",
                                 ConvBnReluStack({c.GlobalDim() + fb[2] + 3, fd[0], fd[1]}, 0));
  for (int i = 0; i < 6; ++i) {
    vote_heads.push_back(
        register_module("vote_head_" + std::to_string(i + 1), VoteHead(fd[1], c.face_hidden)));
  }
  mask_head = ConvBnReluStack({fd[1], c.face_hidden}, 1);
  mask_head->push_back(nn::Sigmoid());
  register_module("mask_head", mask_head);
}

FaceReconOutput FaceReconImpl::forward(const torch::Tensor& feat, const torch::Tensor& global,
                                       const torch::Tensor& vertices,
                                       const torch::Tensor& face_shift_prior) {
  const int64_t B = feat.size(0), N = feat.size(1);
  const auto global_rep = global.view({B, -1, 1}).expand({-1, -1, N});
  const auto block = conv1d_block->forward(feat.permute({0, 2, 1}));
  FaceReconOutput out;
  out.recon = recon_head->forward(block).permute({0, 2, 1});
  const auto decoded =
      face_decoder->forward(torch::cat({global_rep, block, vertices.permute({0, 2, 1})}, 1));
  out.mask = mask_head->forward(decoded).squeeze(1);
  std::vector<torch::Tensor> delta, log_var;
  for (int i = 0; i < 6; ++i) {
    const auto vote = vote_heads[i]->forward(decoded, face_shift_prior.slice(2, 3 * i, 3 * i + 3));
    delta.push_back(vote.slice(2, 0, 3));
    log_var.push_back(vote.slice(2, 3, 4));
  }
  out.face_shift_delta = torch::cat(delta, 2);
  out.face_log_var = torch::cat(log_var, 2);
  return out;
}

PoseNet9DImpl::PoseNet9DImpl(const NetConfig& c) : config(c) {
  c.Check();
  const int fuse = c.FuseDim();
  // Registration order = the official state_dict order.
  rot_green = register_module("rot_green", PoseHead(fuse, c.head, 4));
  rot_red = register_module("rot_red", PoseHead(fuse, c.head, 4));
  face_recon = register_module("face_recon", FaceRecon(c));
  ts = register_module("ts", PoseHead(fuse + 3, c.head, 6));
  pcl_encoder_obs = register_module("pcl_encoder_obs", PclEncoder(c));
  const int prior_in = c.FeatDim() + 2 * c.GlobalDim() + c.seman_channels;
  assignment = register_module(
      "assignment", PriorMlp(prior_in, c.prior_hidden, NetConfig::kNumCategories * c.prior_points));
  deformation = register_module("deformation",
                                PriorMlp(prior_in, c.prior_hidden, NetConfig::kNumCategories * 3));
}

PoseNetOutputs PoseNet9DImpl::Forward(const PoseNetInputs& in, const ForwardOptions& options) {
  const auto& points = in.points;
  RBPSIM_CHECK_EQ(points.dim(), 3);
  const int64_t B = points.size(0), N = points.size(1);
  const bool prior_branch = options.prior_branch || options.face_branch;
  const auto mean = points.mean(1, /*keepdim=*/true);  // [B, 1, 3]
  const auto centred = points - mean;
  const auto seman = torch::zeros({B, N, config.seman_channels}, points.options());

  const GcnPath gcn = options.fused        ? GcnPath::kInference
                      : options.fused_grad ? GcnPath::kTrain
                                           : GcnPath::kReference;
  PoseNetOutputs out;
  const EncoderLevels obs = pcl_encoder_obs->Encode(centred, in.obj_id, in.obs_subsets, gcn);
  out.feat_obs = PclEncoderImpl::Fuse(obs);
  out.global_obs = obs.global;
  const auto fuse =
      torch::cat({out.feat_obs, RepeatPoints(obs.global, N), seman}, 2);  // [B, N, 1830]

  const auto ts_out = ts->forward(torch::cat({fuse, centred}, 2).permute({0, 2, 1}));
  out.Pred_T = ts_out.slice(1, 0, 3) + mean.squeeze(1);
  out.Pred_s_delta = ts_out.slice(1, 3, 6);
  out.Pred_s = out.Pred_s_delta + in.mean_shape;

  const auto fuse_t = fuse.permute({0, 2, 1});
  const auto green = rot_green->forward(fuse_t);
  const auto red = rot_red->forward(fuse_t);
  auto unit = [](const torch::Tensor& v) {
    const auto d = v.slice(1, 1, 4);
    return d / (torch::norm(d, 2, {1}, /*keepdim=*/true) + 1e-6);
  };
  out.p_green_R = unit(green);
  out.p_red_R = unit(red);
  out.f_green_R = torch::sigmoid(green.select(1, 0));
  out.f_red_R = torch::sigmoid(red.select(1, 0));
  if (!prior_branch) return out;

  RBPSIM_CHECK(in.prior.defined());
  const auto& prior = in.prior;
  const int64_t M = prior.size(1);
  RBPSIM_CHECK_EQ(M, config.prior_points);
  const EncoderLevels pri = pcl_encoder_obs->Encode(prior, in.obj_id, in.prior_subsets, gcn);
  const auto feat_prior = PclEncoderImpl::Fuse(pri);
  const auto index =
      in.obj_id.to(torch::kLong) +
      torch::arange(B, in.obj_id.options().dtype(torch::kLong)) * NetConfig::kNumCategories;
  const auto assign_in = torch::cat({fuse, RepeatPoints(pri.global, N)}, 2).permute({0, 2, 1});
  out.assign_mat = assignment->forward(assign_in)
                       .reshape({-1, M, N})
                       .index_select(0, index)
                       .permute({0, 2, 1})
                       .contiguous();  // [B, N, M]
  const auto deform_in = torch::cat({feat_prior, RepeatPoints(pri.global, M),
                                     torch::zeros({B, M, config.seman_channels}, prior.options()),
                                     RepeatPoints(obs.global, M)},
                                    2)
                             .permute({0, 2, 1});
  out.deform_field = deformation->forward(deform_in)
                         .reshape({-1, 3, M})
                         .index_select(0, index)
                         .permute({0, 2, 1})
                         .contiguous();  // [B, M, 3]
  out.nocs_pred = torch::bmm(torch::softmax(out.assign_mat, 2), prior + out.deform_field);
  if (!options.face_branch) return out;

  // prior_nocs_size = 'mean'; use_rectify_normal = 0; detach_prior_shift = 0.
  out.face_shift_prior =
      options.face_hypotheses
          ? FaceShiftFromDistance(FaceDistanceFromNocs(out.nocs_pred, in.mean_shape), out.p_green_R,
                                  out.p_red_R)
          : torch::zeros({B, N, 18}, points.options());
  const FaceReconOutput face = face_recon->forward(torch::cat({out.feat_obs, seman}, 2), obs.global,
                                                   centred, out.face_shift_prior);
  out.recon = face.recon + mean;
  out.face_shift_delta = face.face_shift_delta;
  out.face_shift = face.face_shift_delta + out.face_shift_prior;
  out.face_log_var =
      options.predict_uncertainty ? face.face_log_var : torch::zeros_like(face.face_log_var);
  out.point_mask_conf = face.mask;
  return out;
}

PoolSubsets MakePoolSubsets(const NetConfig& config, int n, PoolMode mode, std::vector<Rng>& rngs) {
  const int n1 = n / config.pool_rate;
  const int n2 = n1 / config.pool_rate;
  const int64_t B = static_cast<int64_t>(rngs.size());
  auto l1 = torch::empty({B, n1}, torch::kLong);
  auto l2 = torch::empty({B, n2}, torch::kLong);
  for (int64_t b = 0; b < B; ++b) {
    const auto s1 = PoolSubset(n, config.pool_rate, mode, rngs[b]);
    const auto s2 = PoolSubset(n1, config.pool_rate, mode, rngs[b]);
    std::copy(s1.begin(), s1.end(), l1[b].data_ptr<int64_t>());
    std::copy(s2.begin(), s2.end(), l2[b].data_ptr<int64_t>());
  }
  return {l1, l2};
}

torch::Tensor FaceDistanceFromNocs(const torch::Tensor& nocs, const torch::Tensor& size) {
  // Same arithmetic as shape_prior_utils.py: (s_norm/2 ∓ c) · |s|.
  const auto diag = torch::norm(size, 2, {1}, /*keepdim=*/true).unsqueeze(1);  // [B, 1, 1]
  const auto s_norm = (size / diag.squeeze(1)).unsqueeze(1);                   // [B, 1, 3]
  const auto x = nocs.select(2, 0), y = nocs.select(2, 1), z = nocs.select(2, 2);
  const auto sx = s_norm.select(2, 0), sy = s_norm.select(2, 1), sz = s_norm.select(2, 2);
  const auto d = diag.squeeze(2);
  return torch::stack({(sy / 2 - y) * d, (sx / 2 - x) * d, (sz / 2 - z) * d, (sx / 2 + x) * d,
                       (sz / 2 + z) * d, (sy / 2 + y) * d},
                      2);
}

torch::Tensor FaceShiftFromDistance(const torch::Tensor& face_dis, const torch::Tensor& green,
                                    const torch::Tensor& red) {
  const auto z = torch::cross(red, green, 1);
  auto term = [&](int face, const torch::Tensor& axis, double sign) {
    return sign * face_dis.slice(2, face, face + 1) * axis.unsqueeze(1);  // [B, N, 3]
  };
  return torch::cat({term(0, green, 1), term(1, red, 1), term(2, z, 1), term(3, red, -1),
                     term(4, z, -1), term(5, green, -1)},
                    2);
}

}  // namespace rbpsim::pose
