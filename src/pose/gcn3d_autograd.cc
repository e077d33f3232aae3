#include "pose/gcn3d_autograd.h"

#include <ATen/Parallel.h>

#include <vector>

#include "core/error.h"
#include "pose/gcn3d_grad_kernels.h"

namespace rbpsim::pose {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

GcnShape MakeShape(const torch::Tensor& neighbors, int64_t supports, int64_t channels) {
  RBPSIM_CHECK(neighbors.dim() == 3 && neighbors.scalar_type() == torch::kLong);
  RBPSIM_CHECK_LE(neighbors.size(2), kMaxFusedNeighbors);
  return {static_cast<int>(neighbors.size(0)), static_cast<int>(neighbors.size(1)),
          static_cast<int>(neighbors.size(2)), static_cast<int>(supports),
          static_cast<int>(channels)};
}

// Rows per forward task: a few hundred thousand multiply-adds each.
int64_t RowGrain(const GcnShape& s) {
  const int64_t work = static_cast<int64_t>(s.neighbors) * s.supports * s.channels;
  return std::max<int64_t>(1, 200000 / std::max<int64_t>(1, work));
}

// Backward runs one task per batch element (its scatters stay inside it); each
// element adds into its own slice of `partial` [B, 3, S·C], summed afterwards in
// a fixed order so the result does not depend on the thread count.
template <typename Fn>
torch::Tensor PerBatchDirections(int64_t batch, int64_t sc, const torch::TensorOptions& o, Fn fn) {
  auto partial = torch::zeros({batch, 3, sc}, o);
  at::parallel_for(0, batch, 1, [&](int64_t begin, int64_t end) {
    for (int64_t b = begin; b < end; ++b) fn(b, partial[b]);
  });
  return partial.sum(0);
}

void CheckGeometry(const torch::Tensor& vertices, const torch::Tensor& neighbors,
                   const torch::Tensor& support) {
  RBPSIM_CHECK(vertices.dim() == 3 && vertices.size(2) == 3);
  RBPSIM_CHECK(vertices.scalar_type() == torch::kFloat || vertices.scalar_type() == torch::kDouble);
  RBPSIM_CHECK(support.scalar_type() == vertices.scalar_type() && support.dim() == 2 &&
               support.size(0) == 3);
  RBPSIM_CHECK(neighbors.size(0) == vertices.size(0) && neighbors.size(1) == vertices.size(1));
}

class SurfaceFunction : public torch::autograd::Function<SurfaceFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& neighbors,
                               const torch::Tensor& vertices, const torch::Tensor& support,
                               int64_t channels) {
    CheckGeometry(vertices, neighbors, support);
    RBPSIM_CHECK(channels > 0 && support.size(1) % channels == 0);
    const auto n = neighbors.contiguous();
    const auto v = vertices.contiguous();
    const auto u = support.contiguous();
    const GcnShape shape = MakeShape(n, u.size(1) / channels, channels);
    auto out = torch::empty({n.size(0), n.size(1), channels}, v.options());
    auto argmax = torch::empty({n.size(0), n.size(1), u.size(1)}, n.options().dtype(torch::kByte));
    AT_DISPATCH_FLOATING_TYPES(v.scalar_type(), "FusedSurfaceGrad", [&] {
      at::parallel_for(0, n.size(0) * n.size(1), RowGrain(shape), [&](int64_t b, int64_t e) {
        SurfaceForwardArgmax<scalar_t>(shape, v.data_ptr<scalar_t>(), n.data_ptr<int64_t>(),
                                       u.data_ptr<scalar_t>(), out.data_ptr<scalar_t>(),
                                       argmax.data_ptr<uint8_t>(), b, e);
      });
    });
    ctx->save_for_backward({n, v, u});
    ctx->saved_data["argmax"] = argmax;
    ctx->saved_data["channels"] = channels;
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &n = saved[0], &v = saved[1], &u = saved[2];
    const auto argmax = ctx->saved_data["argmax"].toTensor();
    const int64_t channels = ctx->saved_data["channels"].toInt();
    const GcnShape shape = MakeShape(n, u.size(1) / channels, channels);
    const auto g = grads[0].contiguous();
    const bool want_v = ctx->needs_input_grad(1);
    torch::Tensor grad_v = want_v ? torch::zeros_like(v) : torch::Tensor();
    torch::Tensor grad_u;
    AT_DISPATCH_FLOATING_TYPES(v.scalar_type(), "FusedSurfaceGradBackward", [&] {
      grad_u =
          PerBatchDirections(n.size(0), u.size(1), u.options(), [&](int64_t b, torch::Tensor p) {
            SurfaceBackward<scalar_t>(shape, v.data_ptr<scalar_t>(), n.data_ptr<int64_t>(),
                                      u.data_ptr<scalar_t>(), argmax.data_ptr<uint8_t>(),
                                      g.data_ptr<scalar_t>(), b, p.data_ptr<scalar_t>(),
                                      want_v ? grad_v.data_ptr<scalar_t>() : nullptr);
          });
    });
    return {torch::Tensor(), grad_v, grad_u, torch::Tensor()};
  }
};

class ConvSupportFunction : public torch::autograd::Function<ConvSupportFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& neighbors,
                               const torch::Tensor& vertices, const torch::Tensor& support,
                               const torch::Tensor& linear) {
    CheckGeometry(vertices, neighbors, support);
    RBPSIM_CHECK(linear.dim() == 3 && linear.scalar_type() == vertices.scalar_type() &&
                 linear.size(0) == vertices.size(0) && linear.size(1) == vertices.size(1));
    const int64_t channels = linear.size(2) - support.size(1);
    RBPSIM_CHECK(channels > 0 && support.size(1) % channels == 0);
    const auto n = neighbors.contiguous();
    const auto v = vertices.contiguous();
    const auto u = support.contiguous();
    const auto f = linear.contiguous();
    const GcnShape shape = MakeShape(n, u.size(1) / channels, channels);
    auto out = torch::empty({n.size(0), n.size(1), channels}, v.options());
    auto argmax = torch::empty({n.size(0), n.size(1), u.size(1)}, n.options().dtype(torch::kByte));
    AT_DISPATCH_FLOATING_TYPES(v.scalar_type(), "FusedConvSupportGrad", [&] {
      at::parallel_for(0, n.size(0) * n.size(1), RowGrain(shape), [&](int64_t b, int64_t e) {
        ConvSupportForwardArgmax<scalar_t>(
            shape, v.data_ptr<scalar_t>(), n.data_ptr<int64_t>(), u.data_ptr<scalar_t>(),
            f.data_ptr<scalar_t>(), out.data_ptr<scalar_t>(), argmax.data_ptr<uint8_t>(), b, e);
      });
    });
    ctx->save_for_backward({n, v, u, f});
    ctx->saved_data["argmax"] = argmax;
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &n = saved[0], &v = saved[1], &u = saved[2], &f = saved[3];
    const auto argmax = ctx->saved_data["argmax"].toTensor();
    const int64_t channels = f.size(2) - u.size(1);
    const GcnShape shape = MakeShape(n, u.size(1) / channels, channels);
    const auto g = grads[0].contiguous();
    const bool want_v = ctx->needs_input_grad(1);
    torch::Tensor grad_v = want_v ? torch::zeros_like(v) : torch::Tensor();
    auto grad_f = torch::zeros_like(f);
    torch::Tensor grad_u;
    AT_DISPATCH_FLOATING_TYPES(v.scalar_type(), "FusedConvSupportGradBackward", [&] {
      grad_u =
          PerBatchDirections(n.size(0), u.size(1), u.options(), [&](int64_t b, torch::Tensor p) {
            ConvSupportBackward<scalar_t>(
                shape, v.data_ptr<scalar_t>(), n.data_ptr<int64_t>(), u.data_ptr<scalar_t>(),
                f.data_ptr<scalar_t>(), argmax.data_ptr<uint8_t>(), g.data_ptr<scalar_t>(), b,
                p.data_ptr<scalar_t>(), want_v ? grad_v.data_ptr<scalar_t>() : nullptr,
                grad_f.data_ptr<scalar_t>());
          });
    });
    return {torch::Tensor(), grad_v, grad_u, grad_f};
  }
};

class PoolFunction : public torch::autograd::Function<PoolFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& features,
                               const torch::Tensor& neighbors, const torch::Tensor& subset,
                               int64_t k) {
    RBPSIM_CHECK(features.dim() == 3 && neighbors.dim() == 3 && subset.dim() == 2);
    RBPSIM_CHECK(neighbors.size(2) >= k && k > 0 && subset.scalar_type() == torch::kLong);
    RBPSIM_CHECK(features.size(0) == neighbors.size(0) && features.size(1) == neighbors.size(1) &&
                 subset.size(0) == features.size(0));
    const auto f = features.contiguous();
    const auto n = neighbors.contiguous();
    const auto s = subset.contiguous();
    const int64_t B = f.size(0), P = s.size(1), C = f.size(2);
    const GcnShape shape{static_cast<int>(B), static_cast<int>(f.size(1)), static_cast<int>(k), 1,
                         static_cast<int>(C)};
    auto out = torch::empty({B, P, C}, f.options());
    auto winner = torch::empty({B, P, C}, n.options().dtype(torch::kInt));
    AT_DISPATCH_FLOATING_TYPES(f.scalar_type(), "FusedPoolGrad", [&] {
      at::parallel_for(0, B, 1, [&](int64_t begin, int64_t end) {
        for (int64_t b = begin; b < end; ++b) {
          PoolForwardArgmax<scalar_t>(shape, static_cast<int>(n.size(2)), n.data_ptr<int64_t>(),
                                      s.data_ptr<int64_t>(), static_cast<int>(P),
                                      f.data_ptr<scalar_t>(), out.data_ptr<scalar_t>(),
                                      winner.data_ptr<int32_t>(), b);
        }
      });
    });
    ctx->saved_data["winner"] = winner;
    ctx->saved_data["vertices"] = f.size(1);
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto winner = ctx->saved_data["winner"].toTensor();
    const int64_t V = ctx->saved_data["vertices"].toInt();
    const auto g = grads[0].contiguous();
    const int64_t B = g.size(0), P = g.size(1), C = g.size(2);
    const GcnShape shape{static_cast<int>(B), static_cast<int>(V), 0, 1, static_cast<int>(C)};
    auto grad_f = torch::zeros({B, V, C}, g.options());
    AT_DISPATCH_FLOATING_TYPES(g.scalar_type(), "FusedPoolGradBackward", [&] {
      at::parallel_for(0, B, 1, [&](int64_t begin, int64_t end) {
        for (int64_t b = begin; b < end; ++b) {
          PoolBackward<scalar_t>(shape, static_cast<int>(P), winner.data_ptr<int32_t>(),
                                 g.data_ptr<scalar_t>(), b, grad_f.data_ptr<scalar_t>());
        }
      });
    });
    return {grad_f, torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor FusedSurfaceGrad(const torch::Tensor& neighbors, const torch::Tensor& vertices,
                               const torch::Tensor& support, int64_t channels) {
  return SurfaceFunction::apply(neighbors, vertices, support, channels);
}

torch::Tensor FusedConvSupportGrad(const torch::Tensor& neighbors, const torch::Tensor& vertices,
                                   const torch::Tensor& support, const torch::Tensor& linear) {
  return ConvSupportFunction::apply(neighbors, vertices, support, linear);
}

torch::Tensor FusedPoolGrad(const torch::Tensor& features, const torch::Tensor& neighbors,
                            const torch::Tensor& subset, int64_t k) {
  return PoolFunction::apply(features, neighbors, subset, k);
}

}  // namespace rbpsim::pose
