#include "pose/gcn3d.h"

#include <ATen/Parallel.h>

#include <cmath>

#include "core/error.h"
#include "pose/gcn3d_autograd.h"
#include "pose/gcn3d_kernels.h"

namespace rbpsim::pose {
namespace F = torch::nn::functional;

torch::Tensor NeighborIndex(const torch::Tensor& vertices, int k) {
  // Same arithmetic as gcn3d.py so that ties and rounding select the same neighbours.
  const auto inner = torch::bmm(vertices, vertices.transpose(1, 2));
  const auto quadratic = torch::sum(vertices * vertices, 2);
  const auto distance = inner * (-2) + quadratic.unsqueeze(1) + quadratic.unsqueeze(2);
  const auto index = std::get<1>(torch::topk(distance, k + 1, -1, /*largest=*/false));
  return index.slice(2, 1).contiguous();
}

torch::Tensor NearestIndex(const torch::Tensor& target, const torch::Tensor& source) {
  const auto inner = torch::bmm(target, source.transpose(1, 2));
  const auto s_norm = torch::sum(source * source, 2);
  const auto t_norm = torch::sum(target * target, 2);
  const auto d = s_norm.unsqueeze(1) + t_norm.unsqueeze(2) - 2 * inner;
  return std::get<1>(torch::topk(d, 1, -1, /*largest=*/false)).squeeze(-1).contiguous();
}

torch::Tensor IndexPoints(const torch::Tensor& tensor, const torch::Tensor& index) {
  const int64_t B = tensor.size(0), V = tensor.size(1), C = tensor.size(2);
  const auto offset = torch::arange(B, index.options()).view({B, 1, 1}) * V;
  const auto flat = (index + offset).reshape({-1});
  return tensor.reshape({B * V, C})
      .index_select(0, flat)
      .view({B, index.size(1), index.size(2), C});
}

torch::Tensor GatherRows(const torch::Tensor& tensor, const torch::Tensor& index) {
  return IndexPoints(tensor, index.unsqueeze(2)).squeeze(2);
}

namespace {

// Unit offsets to the neighbours, [B, V, K, 3] (get_neighbor_direction_norm).
torch::Tensor NeighborDirectionNorm(const torch::Tensor& vertices, const torch::Tensor& neighbors) {
  const auto nbr = IndexPoints(vertices, neighbors);
  return F::normalize(nbr - vertices.unsqueeze(2), F::NormalizeFuncOptions().dim(-1));
}

void CheckPoints(const torch::Tensor& vertices, const torch::Tensor& neighbors) {
  RBPSIM_CHECK_EQ(vertices.dim(), 3);
  RBPSIM_CHECK_EQ(vertices.size(2), 3);
  RBPSIM_CHECK_EQ(neighbors.dim(), 3);
  // double: the gradient tests run the reference path in double as well.
  RBPSIM_CHECK(
      (vertices.scalar_type() == torch::kFloat || vertices.scalar_type() == torch::kDouble) &&
      neighbors.scalar_type() == torch::kLong);
}

GcnShape ShapeOf(const torch::Tensor& neighbors, int supports, int channels) {
  return {static_cast<int>(neighbors.size(0)), static_cast<int>(neighbors.size(1)),
          static_cast<int>(neighbors.size(2)), supports, channels};
}

// Grain chosen so that one task covers a few hundred thousand multiply-adds.
int64_t Grain(const GcnShape& s) {
  const int64_t work = static_cast<int64_t>(s.neighbors) * s.supports * s.channels;
  return std::max<int64_t>(1, 200000 / std::max<int64_t>(1, work));
}

}  // namespace

ConvSurfaceImpl::ConvSurfaceImpl(int kernel_num, int support_num)
    : kernel_num(kernel_num), support_num(support_num) {
  const double stdv = 1.0 / std::sqrt(static_cast<double>(support_num * kernel_num));
  directions = register_parameter(
      "directions", torch::empty({3, support_num * kernel_num}).uniform_(-stdv, stdv));
}

torch::Tensor ConvSurfaceImpl::forward(const torch::Tensor& neighbors,
                                       const torch::Tensor& vertices) {
  CheckPoints(vertices, neighbors);
  const int64_t B = neighbors.size(0), V = neighbors.size(1), K = neighbors.size(2);
  const auto dir = NeighborDirectionNorm(vertices, neighbors);
  const auto support = F::normalize(directions, F::NormalizeFuncOptions().dim(0));
  auto theta = torch::relu(torch::matmul(dir, support));  // [B, V, K, S·C]
  theta = theta.view({B, V, K, support_num, kernel_num});
  return std::get<0>(torch::max(theta, 2)).sum(2);  // [B, V, C]
}

torch::Tensor ConvSurfaceImpl::ForwardFused(const torch::Tensor& neighbors,
                                            const torch::Tensor& vertices) {
  CheckPoints(vertices, neighbors);
  torch::NoGradGuard no_grad;
  const auto v = vertices.contiguous();
  const auto n = neighbors.contiguous();
  const auto support = F::normalize(directions, F::NormalizeFuncOptions().dim(0)).contiguous();
  auto out = torch::empty({n.size(0), n.size(1), kernel_num}, v.options());
  const GcnShape shape = ShapeOf(n, support_num, kernel_num);
  const float* pv = v.data_ptr<float>();
  const int64_t* pn = n.data_ptr<int64_t>();
  const float* pd = support.data_ptr<float>();
  float* po = out.data_ptr<float>();
  at::parallel_for(0, n.size(0) * n.size(1), Grain(shape), [&](int64_t begin, int64_t end) {
    FusedSurface(shape, pv, pn, pd, po, begin, end);
  });
  return out;
}

torch::Tensor ConvSurfaceImpl::ForwardTrain(const torch::Tensor& neighbors,
                                            const torch::Tensor& vertices) {
  CheckPoints(vertices, neighbors);
  const auto support = F::normalize(directions, F::NormalizeFuncOptions().dim(0));
  return FusedSurfaceGrad(neighbors, vertices, support, kernel_num);
}

ConvLayerImpl::ConvLayerImpl(int in_channel, int out_channel, int support_num)
    : in_channel(in_channel), out_channel(out_channel), support_num(support_num) {
  const double stdv = 1.0 / std::sqrt(static_cast<double>(out_channel * (support_num + 1)));
  weights = register_parameter(
      "weights", torch::empty({in_channel, (support_num + 1) * out_channel}).uniform_(-stdv, stdv));
  bias = register_parameter("bias",
                            torch::empty({(support_num + 1) * out_channel}).uniform_(-stdv, stdv));
  directions = register_parameter(
      "directions", torch::empty({3, support_num * out_channel}).uniform_(-stdv, stdv));
}

torch::Tensor ConvLayerImpl::forward(const torch::Tensor& neighbors, const torch::Tensor& vertices,
                                     const torch::Tensor& features) {
  CheckPoints(vertices, neighbors);
  const int64_t B = neighbors.size(0), V = neighbors.size(1), K = neighbors.size(2);
  const auto dir = NeighborDirectionNorm(vertices, neighbors);
  const auto support = F::normalize(directions, F::NormalizeFuncOptions().dim(0));
  const auto theta = torch::relu(torch::matmul(dir, support));  // [B, V, K, S·C]
  const auto out = torch::matmul(features, weights) + bias;     // [B, V, (S+1)·C]
  const auto centre = out.slice(2, 0, out_channel);
  const auto support_features = IndexPoints(out.slice(2, out_channel).contiguous(), neighbors);
  auto activation = (theta * support_features).view({B, V, K, support_num, out_channel});
  activation = std::get<0>(torch::max(activation, 2)).sum(2);
  return centre + activation;
}

torch::Tensor ConvLayerImpl::ForwardFused(const torch::Tensor& neighbors,
                                          const torch::Tensor& vertices,
                                          const torch::Tensor& features) {
  CheckPoints(vertices, neighbors);
  torch::NoGradGuard no_grad;
  const int64_t B = features.size(0), V = features.size(1);
  const auto v = vertices.contiguous();
  const auto n = neighbors.contiguous();
  const auto support = F::normalize(directions, F::NormalizeFuncOptions().dim(0)).contiguous();
  const auto linear =
      torch::addmm(bias, features.reshape({B * V, in_channel}), weights).contiguous();
  auto out = torch::empty({B, V, out_channel}, v.options());
  const GcnShape shape = ShapeOf(n, support_num, out_channel);
  const float* pv = v.data_ptr<float>();
  const int64_t* pn = n.data_ptr<int64_t>();
  const float* pd = support.data_ptr<float>();
  const float* pf = linear.data_ptr<float>();
  float* po = out.data_ptr<float>();
  at::parallel_for(0, B * V, Grain(shape), [&](int64_t begin, int64_t end) {
    FusedConvSupport(shape, pv, pn, pd, pf, po, begin, end);
  });
  return out;
}

torch::Tensor ConvLayerImpl::ForwardTrain(const torch::Tensor& neighbors,
                                          const torch::Tensor& vertices,
                                          const torch::Tensor& features) {
  CheckPoints(vertices, neighbors);
  const int64_t B = features.size(0), V = features.size(1);
  const auto support = F::normalize(directions, F::NormalizeFuncOptions().dim(0));
  const auto linear = torch::addmm(bias, features.reshape({B * V, in_channel}), weights);
  return FusedConvSupportGrad(neighbors, vertices, support, linear.view({B, V, -1}));
}

Pooled PoolLayer(const torch::Tensor& vertices, const torch::Tensor& features,
                 const torch::Tensor& subset, int neighbor_num, const torch::Tensor& sorted_knn,
                 bool fused) {
  if (fused) {
    const auto knn = sorted_knn.defined() && sorted_knn.size(2) >= neighbor_num
                         ? sorted_knn
                         : NeighborIndex(vertices, neighbor_num);
    return {GatherRows(vertices, subset), FusedPoolGrad(features, knn, subset, neighbor_num)};
  }
  const auto nbr = sorted_knn.defined() && sorted_knn.size(2) >= neighbor_num
                       ? sorted_knn.slice(2, 0, neighbor_num)
                       : NeighborIndex(vertices, neighbor_num);
  const auto pooled = std::get<0>(torch::max(IndexPoints(features, nbr), 2));  // [B, V, C]
  return {GatherRows(vertices, subset), GatherRows(pooled, subset)};
}

PclEncoderImpl::PclEncoderImpl(const NetConfig& c) : config(c) {
  const auto& e = c.encoder;
  const int s = c.support_num;
  conv_0 = register_module("conv_0", ConvSurface(e[0], s));
  conv_1 = register_module("conv_1", ConvLayer(e[0], e[1], s));
  conv_2 = register_module("conv_2", ConvLayer(e[1], e[2], s));
  conv_3 = register_module("conv_3", ConvLayer(e[2], e[3], s));
  conv_4 = register_module("conv_4", ConvLayer(e[3], e[4], s));
  bn1 = register_module("bn1", torch::nn::BatchNorm1d(e[1]));
  bn2 = register_module("bn2", torch::nn::BatchNorm1d(e[2]));
  bn3 = register_module("bn3", torch::nn::BatchNorm1d(e[3]));
}

EncoderLevels PclEncoderImpl::Encode(const torch::Tensor& vertices, const torch::Tensor& obj_id,
                                     const PoolSubsets& subsets, GcnPath path) {
  RBPSIM_CHECK_EQ(vertices.dim(), 3);
  const int64_t B = vertices.size(0);
  auto bn_relu = [](torch::nn::BatchNorm1d& bn, const torch::Tensor& x) {
    return torch::relu(bn(x.transpose(1, 2)).transpose(1, 2));
  };
  auto surface = [&](const torch::Tensor& n, const torch::Tensor& v) {
    switch (path) {
      case GcnPath::kInference:
        return conv_0->ForwardFused(n, v);
      case GcnPath::kTrain:
        return conv_0->ForwardTrain(n, v);
      default:
        return conv_0->forward(n, v);
    }
  };
  auto layer = [&](ConvLayer& conv, const torch::Tensor& n, const torch::Tensor& v,
                   const torch::Tensor& f) {
    switch (path) {
      case GcnPath::kInference:
        return conv->ForwardFused(n, v, f);
      case GcnPath::kTrain:
        return conv->ForwardTrain(n, v, f);
      default:
        return conv->forward(n, v, f);
    }
  };
  const bool fused_pool = path == GcnPath::kTrain;
  EncoderLevels out;
  out.one_hot = torch::zeros({B, NetConfig::kNumCategories}, vertices.options())
                    .scatter_(1, obj_id.view({B, 1}).to(torch::kLong), 1.0);
  // k-NN size after pooling: min(k, n / 8) of the level's actual size (the prior has M points).
  auto pooled_k = [&](const torch::Tensor& v) {
    return std::min<int>(config.neighbor_num, static_cast<int>(v.size(1) / 8));
  };
  const auto nbr0 = NeighborIndex(vertices, config.neighbor_num);
  out.fm0 = torch::relu(surface(nbr0, vertices));
  out.fm1 = bn_relu(bn1, layer(conv_1, nbr0, vertices, out.fm0));
  const Pooled p1 =
      PoolLayer(vertices, out.fm1, subsets.level1, config.pool_neighbors, nbr0, fused_pool);
  const auto nbr1 = NeighborIndex(p1.vertices, pooled_k(p1.vertices));
  out.fm2 = bn_relu(bn2, layer(conv_2, nbr1, p1.vertices, p1.features));
  out.fm3 = bn_relu(bn3, layer(conv_3, nbr1, p1.vertices, out.fm2));
  const Pooled p2 =
      PoolLayer(p1.vertices, out.fm3, subsets.level2, config.pool_neighbors, nbr1, fused_pool);
  const auto nbr2 = NeighborIndex(p2.vertices, pooled_k(p2.vertices));
  out.fm4 = layer(conv_4, nbr2, p2.vertices, p2.features);
  out.global = std::get<0>(out.fm4.max(1));
  out.nearest1 = NearestIndex(vertices, p1.vertices);
  out.nearest2 = NearestIndex(vertices, p2.vertices);
  return out;
}

torch::Tensor PclEncoderImpl::Fuse(const EncoderLevels& l) {
  const int64_t N = l.fm0.size(1);
  return torch::cat({l.fm0, l.fm1, GatherRows(l.fm2, l.nearest1), GatherRows(l.fm3, l.nearest1),
                     GatherRows(l.fm4, l.nearest2), l.one_hot.unsqueeze(1).expand({-1, N, -1})},
                    2);
}

}  // namespace rbpsim::pose
