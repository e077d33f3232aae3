// The fused 3D-GCN training layers (pose/gcn3d_autograd.h) against autograd
// through the reference modules: values and gradients w.r.t. features,
// weights, bias, directions and vertices, in double on tiny cases (plus central
// finite differences of the fused function itself) and in float at the cpu
// preset's sizes; exact ties in the max (duplicated points, as sampling with
// replacement makes them); the whole network's parameter gradients; and a
// few SGD steps following the reference path's losses.

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "pose/gcn3d.h"
#include "pose/gcn3d_autograd.h"
#include "pose/posenet.h"

namespace rbpsim::pose {
namespace {

// max |a - b| / max(max |b|, tiny): one number per tensor.
double RelDiff(const torch::Tensor& a, const torch::Tensor& b) {
  const double scale = std::max(b.abs().max().item<double>(), 1e-30);
  return (a - b).abs().max().item<double>() / scale;
}

torch::Tensor Cloud(int64_t b, int64_t n, torch::Dtype dtype) {
  return (torch::randn({b, n, 3}) * 0.1).to(dtype);
}

// Gradients of <out, weights> w.r.t. `leaves`, for a fixed random `weights`.
std::vector<torch::Tensor> Grads(const torch::Tensor& out, const torch::Tensor& weights,
                                 const std::vector<torch::Tensor>& leaves) {
  return torch::autograd::grad({(out * weights).sum()}, leaves);
}

// Central differences of f at a few entries of x, against the analytic gradient.
void ExpectFiniteDifferences(const std::function<torch::Tensor()>& f, torch::Tensor x,
                             const torch::Tensor& analytic, const char* what) {
  torch::NoGradGuard no_grad;
  const int64_t n = x.numel();
  auto flat = x.view({-1});
  int checked = 0;
  for (int64_t i = 0; i < n; i += std::max<int64_t>(1, n / 23)) {
    const double h = 1e-6, x0 = flat[i].item<double>();
    flat[i] = x0 + h;
    const double up = f().item<double>();
    flat[i] = x0 - h;
    const double down = f().item<double>();
    flat[i] = x0;
    const double numeric = (up - down) / (2 * h);
    const double a = analytic.view({-1})[i].item<double>();
    EXPECT_NEAR(a, numeric, 1e-6 * std::max(1.0, std::abs(numeric))) << what << " entry " << i;
    ++checked;
  }
  EXPECT_GE(checked, 20) << what;
}

TEST(FusedGrad, SurfaceMatchesReferenceInDouble) {
  torch::manual_seed(11);
  const auto v = Cloud(2, 30, torch::kDouble).requires_grad_();
  const auto nbr = NeighborIndex(v.detach(), 6);
  ConvSurface conv(5, 3);
  conv->to(torch::kDouble);
  const auto ref = conv->forward(nbr, v);
  const auto fused = conv->ForwardTrain(nbr, v);
  EXPECT_LT(RelDiff(fused, ref), 1e-13);
  const auto w = torch::randn_like(ref);
  const auto g_ref = Grads(ref, w, {v, conv->directions});
  const auto g_fused = Grads(fused, w, {v, conv->directions});
  EXPECT_LT(RelDiff(g_fused[0], g_ref[0]), 1e-12) << "vertices";
  EXPECT_LT(RelDiff(g_fused[1], g_ref[1]), 1e-12) << "directions";
  EXPECT_GT(g_ref[0].abs().max().item<double>(), 1e-3);
  // The neighbour indices stay fixed under the perturbation (k-NN is not differentiable).
  auto loss = [&] { return (conv->ForwardTrain(nbr, v) * w).sum(); };
  ExpectFiniteDifferences(loss, v.detach(), g_fused[0], "vertices");
  ExpectFiniteDifferences(loss, conv->directions.detach(), g_fused[1], "directions");
}

TEST(FusedGrad, LayerMatchesReferenceInDouble) {
  for (int k : {6, 2}) {
    torch::manual_seed(12 + k);
    const auto v = Cloud(2, 30, torch::kDouble).requires_grad_();
    const auto nbr = NeighborIndex(v.detach(), k);
    ConvLayer conv(4, 5, 3);
    conv->to(torch::kDouble);
    const auto x = torch::randn({2, 30, 4}, torch::kDouble).requires_grad_();
    const auto ref = conv->forward(nbr, v, x);
    const auto fused = conv->ForwardTrain(nbr, v, x);
    EXPECT_LT(RelDiff(fused, ref), 1e-13) << "k = " << k;
    const auto w = torch::randn_like(ref);
    const std::vector<torch::Tensor> leaves = {x, conv->weights, conv->bias, conv->directions, v};
    const auto g_ref = Grads(ref, w, leaves);
    const auto g_fused = Grads(fused, w, leaves);
    const char* names[] = {"features", "weights", "bias", "directions", "vertices"};
    for (size_t i = 0; i < leaves.size(); ++i) {
      EXPECT_LT(RelDiff(g_fused[i], g_ref[i]), 1e-12) << names[i] << ", k = " << k;
      EXPECT_GT(g_ref[i].abs().max().item<double>(), 1e-3) << names[i];
    }
    auto loss = [&] { return (conv->ForwardTrain(nbr, v, x) * w).sum(); };
    for (size_t i = 0; i < leaves.size(); ++i)
      ExpectFiniteDifferences(loss, leaves[i].detach(), g_fused[i], names[i]);
  }
}

TEST(FusedGrad, PoolMatchesReferenceInDouble) {
  torch::manual_seed(13);
  const auto v = Cloud(2, 40, torch::kDouble);
  const auto knn = NeighborIndex(v, 6);  // the pool reuses the first 4 columns
  const auto x = torch::randn({2, 40, 7}, torch::kDouble).requires_grad_();
  const auto subset = torch::stack({torch::arange(0, 40, 4), torch::randperm(40).slice(0, 0, 10)});
  const Pooled ref = PoolLayer(v, x, subset, 4, knn);
  const Pooled fused = PoolLayer(v, x, subset, 4, knn, /*fused=*/true);
  EXPECT_EQ(RelDiff(fused.features, ref.features), 0.0);
  EXPECT_EQ(RelDiff(fused.vertices, ref.vertices), 0.0);
  const auto w = torch::randn_like(ref.features);
  // Gradients of rows that win several maxima are summed in another order.
  EXPECT_LT(RelDiff(Grads(fused.features, w, {x})[0], Grads(ref.features, w, {x})[0]), 1e-15);
}

// Float at the cpu preset's level-0 size (N = 256, K = 10, S = 7, 24 channels):
// the forward within 1e-5 of the reference (relative to its largest value),
// gradients within 1e-4 (BLAS and the kernel round differently; a near-tie
// decided the other way would show up as an O(1) difference in one entry).
TEST(FusedGrad, FloatAtCpuPresetSizes) {
  torch::manual_seed(14);
  const auto v = Cloud(4, 256, torch::kFloat).requires_grad_();
  const auto nbr = NeighborIndex(v.detach(), 10);
  ConvSurface surface(24, 7);
  ConvLayer layer(24, 48, 7);
  const auto x = torch::relu(surface->forward(nbr, v)).detach().requires_grad_();
  const auto ref_s = surface->forward(nbr, v);
  const auto fused_s = surface->ForwardTrain(nbr, v);
  const auto ref_l = layer->forward(nbr, v, x);
  const auto fused_l = layer->ForwardTrain(nbr, v, x);
  EXPECT_LT(RelDiff(fused_s, ref_s), 1e-5);
  EXPECT_LT(RelDiff(fused_l, ref_l), 1e-5);
  const auto ws = torch::randn_like(ref_s), wl = torch::randn_like(ref_l);
  const auto gs_ref = Grads(ref_s, ws, {v, surface->directions});
  const auto gs = Grads(fused_s, ws, {v, surface->directions});
  EXPECT_LT(RelDiff(gs[0], gs_ref[0]), 1e-4) << "surface vertices";
  EXPECT_LT(RelDiff(gs[1], gs_ref[1]), 1e-4) << "surface directions";
  const std::vector<torch::Tensor> leaves = {x, layer->weights, layer->bias, layer->directions, v};
  const auto gl_ref = Grads(ref_l, wl, leaves);
  const auto gl = Grads(fused_l, wl, leaves);
  const char* names[] = {"features", "weights", "bias", "directions", "vertices"};
  for (size_t i = 0; i < leaves.size(); ++i) EXPECT_LT(RelDiff(gl[i], gl_ref[i]), 1e-4) << names[i];
}

// Points sampled with replacement (short observations) repeat: a point whose
// neighbours include both copies sees exactly equal values in the max, and the
// gradient must go to the same copy as autograd's (torch.max returns the first
// maximal index on CPU).
TEST(FusedGrad, TiesGoToTheFirstNeighbourAsInAutograd) {
  {
    const auto t = torch::tensor({1.0f, 3.0f, 3.0f, 2.0f});
    EXPECT_EQ(std::get<1>(torch::max(t, 0)).item<int64_t>(), 1);  // the rule matched below
  }
  torch::manual_seed(15);
  const int64_t n = 64;
  auto v = Cloud(2, n, torch::kFloat);
  auto x = torch::randn({2, n, 6});
  for (int64_t i = 0; i < 16; ++i) {  // 16 points per element copied over others
    v.select(1, n - 1 - i).copy_(v.select(1, 3 * i));
    x.select(1, n - 1 - i).copy_(x.select(1, 3 * i));
  }
  v.requires_grad_();
  x.requires_grad_();
  const auto nbr = NeighborIndex(v.detach(), 10);
  ConvLayer layer(6, 8, 7);
  ConvSurface surface(8, 7);
  const auto ref = layer->forward(nbr, v, x) + surface->forward(nbr, v);
  const auto fused = layer->ForwardTrain(nbr, v, x) + surface->ForwardTrain(nbr, v);
  EXPECT_LT(RelDiff(fused, ref), 1e-5);
  const auto w = torch::randn_like(ref);
  const std::vector<torch::Tensor> leaves = {x, layer->weights, v};
  const auto g_ref = Grads(ref, w, leaves);
  const auto g = Grads(fused, w, leaves);
  EXPECT_LT(RelDiff(g[0], g_ref[0]), 1e-5) << "features";
  EXPECT_LT(RelDiff(g[1], g_ref[1]), 1e-5) << "weights";
  EXPECT_LT(RelDiff(g[2], g_ref[2]), 1e-5) << "vertices";
  // The ties exist: some copy pair holds different gradients (one copy won).
  const auto gx = g_ref[0];
  EXPECT_GT((gx.select(1, n - 1) - gx.select(1, 0)).abs().max().item<double>(), 1e-3);
  // Pooling over tied features.
  const auto subset = torch::arange(0, n, 4).view({1, -1}).expand({2, -1}).contiguous();
  const auto pw = torch::randn({2, n / 4, 6});
  const auto p_ref = Grads(PoolLayer(v, x, subset, 4, nbr).features, pw, {x})[0];
  const auto p_fused = Grads(PoolLayer(v, x, subset, 4, nbr, true).features, pw, {x})[0];
  EXPECT_LT(RelDiff(p_fused, p_ref), 1e-6);
}

PoseNetInputs RandomInputs(const NetConfig& c, int batch) {
  PoseNetInputs in;
  in.points = torch::randn({batch, c.num_points, 3}) * 0.05 + torch::tensor({0.0f, 0.0f, 0.8f});
  in.obj_id = torch::arange(batch, torch::kLong) % NetConfig::kNumCategories;
  in.mean_shape = torch::full({batch, 3}, 0.1f);
  in.prior = torch::rand({batch, c.prior_points, 3}) - 0.5;
  std::vector<Rng> rngs;
  for (int b = 0; b < batch; ++b) rngs.emplace_back(b);
  in.obs_subsets = MakePoolSubsets(c, c.num_points, PoolMode::kRandom, rngs);
  in.prior_subsets = MakePoolSubsets(c, c.prior_points, PoolMode::kRandom, rngs);
  return in;
}

// Smooth (squares, not L1): an L1 term flips its gradient's sign for outputs
// within rounding of 0, which would differ between any two implementations.
torch::Tensor StandInLoss(const PoseNetOutputs& o) {
  return o.p_green_R.square().sum() + o.p_red_R.square().sum() + o.f_green_R.sum() +
         o.f_red_R.sum() + o.Pred_T.square().sum() + o.Pred_s.square().sum() +
         o.nocs_pred.square().mean() * 10 + o.deform_field.square().mean() +
         o.face_shift.square().mean() + o.recon.square().mean();
}

// The cpu preset network, all branches, batch 4: every output and every
// parameter's gradient (2 relative-norm figures per tensor) agree between the
// fused and the reference 3D-GCN layers.
TEST(FusedGrad, WholeNetworkGradientsMatchReference) {
  torch::manual_seed(16);
  const NetConfig c = NetConfig::Cpu();
  PoseNet9D net(c);
  net->train();
  const PoseNetInputs in = RandomInputs(c, 4);
  ForwardOptions o;
  o.face_branch = true;
  auto grads = [&](bool fused_grad) {
    o.fused_grad = fused_grad;
    torch::manual_seed(7);  // dropout
    net->zero_grad();
    const auto out = net->Forward(in, o);
    const auto loss = StandInLoss(out);
    loss.backward();
    std::vector<torch::Tensor> g;
    for (const auto& p : net->parameters())
      g.push_back(p.grad().defined() ? p.grad().clone() : p.grad());
    return std::make_pair(loss.item<double>(), g);
  };
  const auto [ref_loss, ref] = grads(false);
  const auto [fused_loss, fused] = grads(true);
  EXPECT_NEAR(fused_loss, ref_loss, 1e-5 * std::abs(ref_loss));
  const auto names = net->named_parameters().keys();
  // Biases right before a batch norm (and ts.bn2's, whose shift bn3 removes
  // after the max over points) have a zero gradient up to rounding: a floor of
  // 1e-6 of the whole gradient's norm keeps their noise out of the comparison.
  double all = 0;
  for (const auto& g : ref) all += g.defined() ? std::pow(g.norm().item<double>(), 2) : 0;
  all = std::sqrt(all);
  int encoder = 0;
  double worst_encoder = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(ref[i].defined(), fused[i].defined()) << names[i];
    if (!ref[i].defined()) continue;
    const double diff = (fused[i] - ref[i]).norm().item<double>();
    const double norm = ref[i].norm().item<double>();
    // The heads' gradients see the encoder's forward only, which differs by float
    // rounding (~1e-6); their max over points and ReLU boundaries turn that into
    // up to ~4e-3 relative (measured: rot_green.conv1 2e-4, face_recon.conv1d_block.0
    // 4e-3), as any other rounding of the same forward would.
    const bool gcn = names[i].rfind("pcl_encoder_obs.conv_", 0) == 0;
    EXPECT_LE(diff, (gcn ? 1e-4 : 2e-2) * norm + 1e-6 * all) << names[i] << " |g| " << norm;
    if (gcn) {
      ++encoder;
      worst_encoder = std::max(worst_encoder, diff / norm);
      EXPECT_GT(norm, 1e-3 * all) << names[i];  // a real gradient, compared to 1e-4
    }
  }
  std::printf("3D-GCN parameters: worst relative gradient difference %.2g\n", worst_encoder);
  EXPECT_EQ(encoder, 13);  // conv_0 directions; conv_1..4 weights, bias, directions
}

// Three SGD steps on a batch of 4 follow the reference path's losses (SGD, not
// Adam: Adam's first steps are ±lr whatever the gradient's size, so rounding
// noise in gradients that are zero by symmetry, e.g. biases before a batch
// norm, would move weights by lr). Overfitting through the fused path is
// checked by pose/train_test (Trainer.OverfitsEightSamples*), whose trainer
// now runs the fused layers.
TEST(FusedGrad, SgdStepsFollowReferencePath) {
  NetConfig c = NetConfig::Cpu();
  c.preset = "custom";
  c.num_points = c.prior_points = 128;
  const auto run = [&](bool fused_grad) {
    torch::manual_seed(17);
    PoseNet9D net(c);
    net->train();
    for (auto* head : {&net->rot_green, &net->rot_red, &net->ts}) (*head)->drop1->eval();
    const PoseNetInputs in = RandomInputs(c, 4);
    const auto target = torch::randn({4, 3}) * 0.05;
    torch::optim::SGD opt(net->parameters(), torch::optim::SGDOptions(1e-4));
    ForwardOptions o;
    o.prior_branch = true;
    o.fused_grad = fused_grad;
    std::vector<double> losses;
    for (int i = 0; i < 4; ++i) {
      opt.zero_grad();
      const auto out = net->Forward(in, o);
      const auto loss = (out.Pred_T - in.points.mean(1) - target).square().sum() * 100 +
                        (out.p_green_R - torch::tensor({0.0f, 1.0f, 0.0f})).square().sum() +
                        out.deform_field.square().mean();
      loss.backward();
      opt.step();
      losses.push_back(loss.item<double>());
    }
    return losses;
  };
  const auto fused = run(true);
  const auto ref = run(false);
  std::printf("losses, fused / reference:");
  for (size_t i = 0; i < ref.size(); ++i) std::printf(" %.6f / %.6f;", fused[i], ref[i]);
  std::printf("\n");
  EXPECT_LT(fused.back(), fused.front());  // the steps descend (dropout off)
  for (size_t i = 0; i < ref.size(); ++i) EXPECT_NEAR(fused[i], ref[i], 1e-4 * ref[i]) << i;
}

}  // namespace
}  // namespace rbpsim::pose
