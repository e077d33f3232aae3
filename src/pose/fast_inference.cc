#include "pose/fast_inference.h"

#include <chrono>

#include "core/error.h"

namespace rbpsim::pose {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Folded {
  torch::Tensor w;  // [out, in]
  torch::Tensor b;  // [out]
};

// conv (k = 1) followed by eval-mode batch norm → one affine map.
Folded FoldConvBn(const torch::nn::Conv1d& conv, const torch::nn::BatchNorm1d& bn) {
  const auto w = conv->weight.squeeze(2);
  const auto scale = bn->weight / torch::sqrt(bn->running_var + bn->options.eps());
  return {w * scale.unsqueeze(1), (conv->bias - bn->running_mean) * scale + bn->bias};
}

}  // namespace

FastPoseNet::FastPoseNet(PoseNet9D net) : net_(std::move(net)) {
  torch::NoGradGuard no_grad;
  const NetConfig& c = net_->config;
  const auto& e = c.encoder;
  h1_ = c.head[0];
  PoseHead heads[3] = {net_->rot_green, net_->rot_red, net_->ts};
  std::vector<torch::Tensor> l0, l1, l2, oh, gl, b1;
  const int feat = c.FeatDim();
  for (int h = 0; h < 3; ++h) {
    const Folded f1 = FoldConvBn(heads[h]->conv1, heads[h]->bn1);  // [H1, in]
    int col = 0;
    auto take = [&](int n) {
      auto block = f1.w.slice(1, col, col + n);
      col += n;
      return block;
    };
    const auto w_fm01 = take(e[0] + e[1]);
    const auto w_fm23 = take(e[2] + e[3]);
    const auto w_fm4 = take(e[4]);
    const auto w_onehot = take(NetConfig::kNumCategories);
    RBPSIM_CHECK_EQ(col, feat);
    const auto w_global = take(c.GlobalDim());
    take(c.seman_channels);  // multiplies zeros
    // The T/s head also sees the centred xyz; the rotation heads get zero weights there.
    const auto w_xyz = h == 2 ? take(3) : torch::zeros({h1_, 3});
    RBPSIM_CHECK_EQ(col, f1.w.size(1));
    l0.push_back(torch::cat({w_fm01, w_xyz}, 1));
    l1.push_back(w_fm23);
    l2.push_back(w_fm4);
    oh.push_back(w_onehot);
    gl.push_back(w_global);
    b1.push_back(f1.b);
    const Folded f2 = FoldConvBn(heads[h]->conv2, heads[h]->bn2);
    const Folded f3 = FoldConvBn(heads[h]->conv3, heads[h]->bn3);
    tails_[h] = {f2.w.t().contiguous(),
                 f2.b,
                 f3.w.t().contiguous(),
                 f3.b,
                 heads[h]->conv4->weight.squeeze(2).t().contiguous(),
                 heads[h]->conv4->bias.clone()};
  }
  // Stacked along output channels: [in_block, 3·H1], for x · W.
  w_level0_ = torch::cat(l0, 0).t().contiguous();
  w_level1_ = torch::cat(l1, 0).t().contiguous();
  w_level2_ = torch::cat(l2, 0).t().contiguous();
  w_onehot_ = torch::cat(oh, 0).t().contiguous();
  w_global_ = torch::cat(gl, 0).t().contiguous();
  b1_ = torch::cat(b1, 0).contiguous();
}

PoseNetOutputs FastPoseNet::Infer(const torch::Tensor& points, const torch::Tensor& obj_id,
                                  const torch::Tensor& mean_shape, const PoolSubsets& subsets,
                                  StageTimes* times) {
  torch::NoGradGuard no_grad;
  RBPSIM_CHECK(!net_->is_training());
  const int64_t B = points.size(0), N = points.size(1);
  const auto t0 = Clock::now();
  const auto mean = points.mean(1, /*keepdim=*/true);
  const auto centred = (points - mean).contiguous();
  const EncoderLevels lv =
      net_->pcl_encoder_obs->Encode(centred, obj_id, subsets, GcnPath::kInference);
  const auto t1 = Clock::now();

  // Layer 1 of all three heads: [B·N, 3·H1].
  const int64_t H = 3 * h1_;
  auto x = torch::matmul(torch::cat({lv.fm0, lv.fm1, centred}, 2), w_level0_);  // [B, N, 3H1]
  const auto l1 = torch::matmul(torch::cat({lv.fm2, lv.fm3}, 2), w_level1_);    // [B, N/4, 3H1]
  const auto l2 = torch::matmul(lv.fm4, w_level2_);                             // [B, N/16, 3H1]
  const auto bias = torch::addmm(b1_, lv.global, w_global_) + torch::matmul(lv.one_hot, w_onehot_);
  x.add_(GatherRows(l1, lv.nearest1)).add_(GatherRows(l2, lv.nearest2)).add_(bias.unsqueeze(1));
  x.relu_();
  const auto flat = x.view({B * N, H});
  const auto t2 = Clock::now();

  torch::Tensor head_out[3];
  for (int h = 0; h < 3; ++h) {
    const Tail& t = tails_[h];
    const auto xh = flat.slice(1, h * h1_, (h + 1) * h1_);
    auto y = torch::addmm(t.b2, xh, t.w2).relu_();  // [B·N, H2]
    y = std::get<0>(y.view({B, N, -1}).max(1));     // [B, H2]
    y = torch::addmm(t.b3, y, t.w3).relu_();
    head_out[h] = torch::addmm(t.b4, y, t.w4);  // [B, out]
  }
  const auto t3 = Clock::now();

  PoseNetOutputs out;
  auto unit = [](const torch::Tensor& v) {
    const auto d = v.slice(1, 1, 4);
    return d / (torch::norm(d, 2, {1}, /*keepdim=*/true) + 1e-6);
  };
  out.p_green_R = unit(head_out[0]);
  out.p_red_R = unit(head_out[1]);
  out.f_green_R = torch::sigmoid(head_out[0].select(1, 0));
  out.f_red_R = torch::sigmoid(head_out[1].select(1, 0));
  out.Pred_T = head_out[2].slice(1, 0, 3) + mean.squeeze(1);
  out.Pred_s_delta = head_out[2].slice(1, 3, 6);
  out.Pred_s = out.Pred_s_delta + mean_shape;
  out.global_obs = lv.global;
  if (times) {
    times->Add("encoder (3D-GCN)", Ms(t0, t1));
    times->Add("heads layer 1 (shared)", Ms(t1, t2));
    times->Add("heads layers 2-4", Ms(t2, t3));
  }
  return out;
}

}  // namespace rbpsim::pose
