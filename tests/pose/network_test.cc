// PoseNet9D: module output shapes, the official key layout, the fast inference
// path against the reference modules, and determinism of pooling.

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "pose/checkpoint.h"
#include "pose/fast_inference.h"
#include "pose/posenet.h"

namespace rbpsim::pose {
namespace {

std::vector<int64_t> Sizes(const torch::Tensor& t) { return t.sizes().vec(); }

PoseNetInputs MakeInputs(const NetConfig& c, int B, PoolMode mode, uint64_t seed) {
  torch::manual_seed(seed);
  PoseNetInputs in;
  in.points = torch::randn({B, c.num_points, 3}) * 0.05 + torch::tensor({0.0f, 0.0f, 0.8f});
  in.obj_id = torch::arange(B, torch::kLong) % 6;
  in.mean_shape = torch::rand({B, 3}) * 0.2 + 0.05;
  in.prior = torch::rand({B, c.prior_points, 3}) - 0.5;
  std::vector<Rng> r1, r2;
  for (int b = 0; b < B; ++b) {
    r1.push_back(Rng::Derive(seed, {1, static_cast<uint64_t>(b)}));
    r2.push_back(Rng::Derive(seed, {2, static_cast<uint64_t>(b)}));
  }
  in.obs_subsets = MakePoolSubsets(c, c.num_points, mode, r1);
  in.prior_subsets = MakePoolSubsets(c, c.prior_points, mode, r2);
  return in;
}

// Weights of O(1) effect and non-trivial batch-norm statistics (so that folding
// them is exercised): the official init, N(0, 0.001), gives near-constant outputs.
void Randomize(PoseNet9D& net) {
  torch::NoGradGuard g;
  for (auto& b : net->named_buffers()) {
    if (b.key().find("running_mean") != std::string::npos) b.value().normal_(0, 0.2);
    if (b.key().find("running_var") != std::string::npos) b.value().uniform_(0.5, 1.5);
  }
  for (auto& p : net->named_parameters()) {
    if (p.value().dim() == 3)
      p.value().normal_(0, 1.0 / std::sqrt(static_cast<double>(p.value().size(1))));
  }
}

// Reduced widths keep the test fast; the layout is the paper's.
NetConfig SmallConfig() {
  NetConfig c = NetConfig::Cpu();
  c.preset = "custom";
  c.num_points = 128;
  c.prior_points = 128;
  return c;
}

TEST(PoseNet, PaperKeysAndShapesMatchTheOfficialList) {
  torch::NoGradGuard no_grad;
  PoseNet9D net(NetConfig::Paper());
  const auto state = NamedState(net);
  std::ifstream in(std::string(RBPSIM_SOURCE_DIR) +
                   "/tests/pose/data/rbp_pose_state_dict_keys.txt");
  ASSERT_TRUE(in.good());
  std::string line;
  size_t listed = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key, shape;
    ls >> key;
    std::getline(ls, shape);
    ASSERT_EQ(key.rfind("posenet.", 0), 0u);
    const auto it = state.find(key.substr(8));
    ASSERT_NE(it, state.end()) << key;
    std::ostringstream got;
    got << "[";
    for (int64_t d = 0; d < it->second.dim(); ++d) got << (d ? ", " : "") << it->second.size(d);
    got << "]";
    EXPECT_EQ(" " + got.str(), shape) << key;
    ++listed;
  }
  EXPECT_EQ(listed, state.size());  // and nothing extra
  int64_t inference = 0, total = 0;
  for (const auto& p : net->named_parameters()) {
    total += p.value().numel();
    const auto& k = p.key();
    if (k.rfind("rot_", 0) == 0 || k.rfind("ts.", 0) == 0 || k.rfind("pcl_encoder_obs", 0) == 0) {
      inference += p.value().numel();
    }
  }
  // rbp_pose_reference.md §1.5: 14.75 M in all, 8.63 M on the inference path.
  EXPECT_NEAR(total / 1e6, 14.75, 0.01);
  EXPECT_NEAR(inference / 1e6, 8.63, 0.01);
}

TEST(PoseNet, AllBranchesHaveTheDocumentedShapes) {
  const NetConfig c = SmallConfig();
  PoseNet9D net(c);
  Randomize(net);
  net->eval();
  const int B = 3;
  const auto in = MakeInputs(c, B, PoolMode::kStrided, 1);
  ForwardOptions opt;
  opt.face_branch = true;
  const auto out = net->Forward(in, opt);
  const int64_t N = c.num_points, M = c.prior_points;
  EXPECT_EQ(Sizes(out.p_green_R), (std::vector<int64_t>{B, 3}));
  EXPECT_EQ(Sizes(out.p_red_R), (std::vector<int64_t>{B, 3}));
  EXPECT_EQ(Sizes(out.f_green_R), (std::vector<int64_t>{B}));
  EXPECT_EQ(Sizes(out.f_red_R), (std::vector<int64_t>{B}));
  EXPECT_EQ(Sizes(out.Pred_T), (std::vector<int64_t>{B, 3}));
  EXPECT_EQ(Sizes(out.Pred_s), (std::vector<int64_t>{B, 3}));
  EXPECT_EQ(Sizes(out.feat_obs), (std::vector<int64_t>{B, N, c.FeatDim()}));
  EXPECT_EQ(Sizes(out.assign_mat), (std::vector<int64_t>{B, N, M}));
  EXPECT_EQ(Sizes(out.deform_field), (std::vector<int64_t>{B, M, 3}));
  EXPECT_EQ(Sizes(out.nocs_pred), (std::vector<int64_t>{B, N, 3}));
  EXPECT_EQ(Sizes(out.recon), (std::vector<int64_t>{B, N, 3}));
  EXPECT_EQ(Sizes(out.face_shift), (std::vector<int64_t>{B, N, 18}));
  EXPECT_EQ(Sizes(out.face_shift_prior), (std::vector<int64_t>{B, N, 18}));
  EXPECT_EQ(Sizes(out.face_log_var), (std::vector<int64_t>{B, N, 6}));
  EXPECT_EQ(Sizes(out.point_mask_conf), (std::vector<int64_t>{B, N}));
  // Unit axis vectors, confidences in (0, 1).
  EXPECT_LT((out.p_green_R.norm(2, 1) - 1).abs().max().item<double>(), 1e-5);
  EXPECT_TRUE((out.f_red_R > 0).all().item<bool>() && (out.f_red_R < 1).all().item<bool>());
  // The heads alone, as modules.
  const auto x = torch::randn({B, c.FuseDim(), 17});
  EXPECT_EQ(Sizes(net->rot_green->forward(x)), (std::vector<int64_t>{B, 4}));
  EXPECT_EQ(Sizes(net->ts->forward(torch::randn({B, c.FuseDim() + 3, 17}))),
            (std::vector<int64_t>{B, 6}));
  // Inference-only call computes no training branch.
  const auto lean = net->Forward(in, ForwardOptions{});
  EXPECT_FALSE(lean.nocs_pred.defined());
  EXPECT_FALSE(lean.face_shift.defined());
  EXPECT_TRUE(torch::allclose(lean.Pred_T, out.Pred_T));
}

TEST(PoseNet, FaceShiftPriorFollowsTheFormula) {
  // One point at NOCS (0.1, -0.2, 0.05), size (0.3, 0.4, 0.5), axes y = e_y, x = e_x.
  const auto nocs = torch::tensor({0.1f, -0.2f, 0.05f}).view({1, 1, 3});
  const auto size = torch::tensor({0.3f, 0.4f, 0.5f}).view({1, 3});
  const auto dis = FaceDistanceFromNocs(nocs, size);
  const double d = std::sqrt(0.09 + 0.16 + 0.25);
  const double expect[6] = {0.2 + 0.2 * d,  0.15 - 0.1 * d,  0.25 - 0.05 * d,
                            0.15 + 0.1 * d, 0.25 + 0.05 * d, 0.2 - 0.2 * d};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(dis[0][0][i].item<double>(), expect[i], 1e-6);
  const auto shift = FaceShiftFromDistance(dis, torch::tensor({0.0f, 1.0f, 0.0f}).view({1, 3}),
                                           torch::tensor({1.0f, 0.0f, 0.0f}).view({1, 3}));
  // z = x × y = e_z; faces y+, x+, z+, x-, z-, y-.
  EXPECT_NEAR(shift[0][0][1].item<double>(), expect[0], 1e-6);
  EXPECT_NEAR(shift[0][0][3].item<double>(), expect[1], 1e-6);
  EXPECT_NEAR(shift[0][0][8].item<double>(), expect[2], 1e-6);
  EXPECT_NEAR(shift[0][0][9].item<double>(), -expect[3], 1e-6);
  EXPECT_NEAR(shift[0][0][14].item<double>(), -expect[4], 1e-6);
  EXPECT_NEAR(shift[0][0][16].item<double>(), -expect[5], 1e-6);
}

TEST(PoseNet, FastInferenceMatchesReference) {
  for (const NetConfig& c : {SmallConfig(), NetConfig::Cpu()}) {
    torch::manual_seed(3);
    PoseNet9D net(c);
    Randomize(net);
    net->eval();
    const auto in = MakeInputs(c, 4, PoolMode::kRandom, 9);
    const auto ref = net->Forward(in, ForwardOptions{});
    FastPoseNet fast(net);
    const auto out = fast.Infer(in.points, in.obj_id, in.mean_shape, in.obs_subsets);
    auto diff = [](const torch::Tensor& a, const torch::Tensor& b) {
      return (a - b).abs().max().item<double>();
    };
    EXPECT_LT(diff(ref.p_green_R, out.p_green_R), 1e-5);
    EXPECT_LT(diff(ref.p_red_R, out.p_red_R), 1e-5);
    EXPECT_LT(diff(ref.f_green_R, out.f_green_R), 1e-5);
    EXPECT_LT(diff(ref.f_red_R, out.f_red_R), 1e-5);
    EXPECT_LT(diff(ref.Pred_T, out.Pred_T), 1e-5);
    EXPECT_LT(diff(ref.Pred_s, out.Pred_s), 1e-5);
    EXPECT_GT(ref.f_green_R.std().item<double>(), 1e-3);  // outputs vary across objects
  }
}

TEST(PoseNet, SeededRandomPoolingIsDeterministic) {
  const NetConfig c = SmallConfig();
  torch::manual_seed(4);
  PoseNet9D net(c);
  Randomize(net);
  net->eval();
  FastPoseNet fast(net);
  const auto a = MakeInputs(c, 2, PoolMode::kRandom, 21);
  const auto b = MakeInputs(c, 2, PoolMode::kRandom, 21);
  const auto o1 = fast.Infer(a.points, a.obj_id, a.mean_shape, a.obs_subsets);
  const auto o2 = fast.Infer(b.points, b.obj_id, b.mean_shape, b.obs_subsets);
  EXPECT_TRUE(torch::equal(o1.p_green_R, o2.p_green_R));
  EXPECT_TRUE(torch::equal(o1.Pred_T, o2.Pred_T));
  // Another seed picks other pooled points and changes the output.
  auto c2 = a;
  std::vector<Rng> r = {Rng(99), Rng(100)};
  c2.obs_subsets = MakePoolSubsets(c, c.num_points, PoolMode::kRandom, r);
  const auto o3 = fast.Infer(c2.points, c2.obj_id, c2.mean_shape, c2.obs_subsets);
  EXPECT_FALSE(torch::equal(o1.Pred_s, o3.Pred_s));
}

}  // namespace
}  // namespace rbpsim::pose
