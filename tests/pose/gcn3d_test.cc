// 3D-GCN layers: output shapes, fused vs reference agreement, k-NN and pooling.

#include "pose/gcn3d.h"

#include <gtest/gtest.h>

#include "core/rng.h"
#include "pose/posenet.h"

namespace rbpsim::pose {
namespace {

torch::Tensor RandomCloud(int64_t b, int64_t n, uint64_t seed) {
  torch::manual_seed(seed);
  return torch::randn({b, n, 3}) * 0.1;
}

double MaxDiff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

TEST(Gcn3d, NeighborIndexExcludesSelfAndIsSorted) {
  const auto v = RandomCloud(2, 50, 1);
  const auto nbr = NeighborIndex(v, 6);
  ASSERT_EQ(nbr.sizes(), (std::vector<int64_t>{2, 50, 6}));
  const auto a = v.accessor<float, 3>();
  const auto n = nbr.accessor<int64_t, 3>();
  for (int b = 0; b < 2; ++b) {
    for (int i = 0; i < 50; ++i) {
      // Brute force: the 6 nearest other points, in order.
      std::vector<std::pair<double, int>> d;
      for (int j = 0; j < 50; ++j) {
        if (j == i) continue;
        double s = 0;
        for (int k = 0; k < 3; ++k) s += std::pow(a[b][i][k] - a[b][j][k], 2);
        d.push_back({s, j});
      }
      std::sort(d.begin(), d.end());
      for (int k = 0; k < 6; ++k) EXPECT_EQ(n[b][i][k], d[k].second);
    }
  }
  const auto nearest = NearestIndex(v, v.slice(1, 0, 10));
  ASSERT_EQ(nearest.sizes(), (std::vector<int64_t>{2, 50}));
  for (int i = 0; i < 10; ++i) EXPECT_EQ(nearest[0][i].item<int64_t>(), i);
}

TEST(Gcn3d, FusedSurfaceMatchesReference) {
  const auto v = RandomCloud(3, 200, 2);
  const auto nbr = NeighborIndex(v, 10);
  ConvSurface conv(32, 7);
  const auto ref = conv->forward(nbr, v);
  const auto fused = conv->ForwardFused(nbr, v);
  ASSERT_EQ(ref.sizes(), (std::vector<int64_t>{3, 200, 32}));
  EXPECT_LT(MaxDiff(ref, fused), 1e-5);
  EXPECT_GT(ref.abs().max().item<double>(), 0.5);  // not a trivial all-zero output
}

TEST(Gcn3d, FusedLayerMatchesReference) {
  for (int k : {10, 8, 2}) {
    const auto v = RandomCloud(2, 128, 3 + k);
    const auto nbr = NeighborIndex(v, k);
    ConvLayer conv(24, 40, 7);
    const auto x = torch::randn({2, 128, 24});
    const auto ref = conv->forward(nbr, v, x);
    const auto fused = conv->ForwardFused(nbr, v, x);
    ASSERT_EQ(ref.sizes(), (std::vector<int64_t>{2, 128, 40}));
    EXPECT_LT(MaxDiff(ref, fused), 1e-5) << "k = " << k;
  }
}

TEST(Gcn3d, PoolLayerTakesNeighbourMaxAtSubset) {
  const auto v = RandomCloud(1, 40, 4);
  const auto x = torch::randn({1, 40, 5});
  const auto subset = torch::arange(0, 40, 4).view({1, 10});
  const Pooled p = PoolLayer(v, x, subset, 4);
  ASSERT_EQ(p.vertices.sizes(), (std::vector<int64_t>{1, 10, 3}));
  ASSERT_EQ(p.features.sizes(), (std::vector<int64_t>{1, 10, 5}));
  const auto nbr = NeighborIndex(v, 4);
  for (int i = 0; i < 10; ++i) {
    const int src = 4 * i;
    EXPECT_TRUE(torch::equal(p.vertices[0][i], v[0][src]));
    auto expect = x[0].index_select(0, nbr[0][src]).amax(0);
    EXPECT_TRUE(torch::equal(p.features[0][i], expect));
  }
}

TEST(Gcn3d, EncoderShapesAndFusedAgreement) {
  NetConfig c = NetConfig::Cpu();
  torch::manual_seed(5);
  PclEncoder enc(c);
  enc->eval();
  const int B = 2;
  const auto v = RandomCloud(B, c.num_points, 6);
  const auto obj = torch::tensor({1, 4}, torch::kLong);
  std::vector<Rng> rngs = {Rng(1), Rng(2)};
  const PoolSubsets subsets = MakePoolSubsets(c, c.num_points, PoolMode::kRandom, rngs);
  const EncoderLevels ref = enc->Encode(v, obj, subsets, GcnPath::kReference);
  const EncoderLevels fused = enc->Encode(v, obj, subsets, GcnPath::kInference);
  const int64_t n1 = c.Level1Points(), n2 = c.Level2Points();
  EXPECT_EQ(ref.fm0.sizes(), (std::vector<int64_t>{B, c.num_points, c.encoder[0]}));
  EXPECT_EQ(ref.fm1.sizes(), (std::vector<int64_t>{B, c.num_points, c.encoder[1]}));
  EXPECT_EQ(ref.fm2.sizes(), (std::vector<int64_t>{B, n1, c.encoder[2]}));
  EXPECT_EQ(ref.fm3.sizes(), (std::vector<int64_t>{B, n1, c.encoder[3]}));
  EXPECT_EQ(ref.fm4.sizes(), (std::vector<int64_t>{B, n2, c.encoder[4]}));
  EXPECT_EQ(ref.global.sizes(), (std::vector<int64_t>{B, c.encoder[4]}));
  const auto feat = PclEncoderImpl::Fuse(ref);
  EXPECT_EQ(feat.sizes(), (std::vector<int64_t>{B, c.num_points, c.FeatDim()}));
  EXPECT_EQ(feat[1][0][c.FeatDim() - 6 + 4].item<float>(), 1.0f);  // one-hot of laptop
  EXPECT_LT(MaxDiff(feat, PclEncoderImpl::Fuse(fused)), 1e-5);
  EXPECT_LT(MaxDiff(ref.global, fused.global), 1e-5);
}

}  // namespace
}  // namespace rbpsim::pose
