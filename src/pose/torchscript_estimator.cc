#include "pose/torchscript_estimator.h"

#include <torch/script.h>
#include <torch/torch.h>

#include <cmath>

#include "core/error.h"
#include "core/fs.h"

namespace rbpsim::pose {
namespace {

torch::Tensor ToTensor(const Points3f& points) {
  return torch::from_blob(const_cast<float*>(points.data()), {points.rows(), 3}, torch::kFloat32)
      .clone();
}

// A [rows, cols] (or [rows] when cols == 0) floating tensor as doubles, row-major.
std::vector<double> Values(const torch::Tensor& v, std::vector<int64_t> shape, const char* name,
                           const std::string& where) {
  if (!v.is_floating_point() || v.sizes().vec() != shape)
    ThrowInputError("{}: output {} must be a floating tensor of shape {} (got {} {})", where, name,
                    fmt::format("[{}]", fmt::join(shape, ", ")), std::string(v.dtype().name()),
                    fmt::format("[{}]", fmt::join(v.sizes().vec(), ", ")));
  const torch::Tensor d = v.detach().to(torch::kCPU, torch::kFloat64).contiguous();
  return std::vector<double>(d.data_ptr<double>(), d.data_ptr<double>() + d.numel());
}

}  // namespace

struct TorchscriptEstimator::Impl {
  TorchscriptOptions options;
  torch::jit::Module module;
  std::array<torch::Tensor, kNumCategories> priors;
};

TorchscriptEstimator::TorchscriptEstimator(const TorchscriptOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  std::error_code ec;
  if (options.path.empty()) ThrowInputError("--estimator torchscript:PATH: PATH is missing");
  if (!fs::is_regular_file(options.path, ec))
    ThrowInputError("{}: no such file (--estimator torchscript:PATH)", options.path);
  if (options.threads > 0) torch::set_num_threads(options.threads);
  try {
    impl_->module = torch::jit::load(options.path, torch::kCPU);
  } catch (const std::exception& e) {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    ThrowInputError("{}: not a TorchScript archive (torch.jit.save): {}", options.path, what);
  }
  impl_->module.eval();
  if (!impl_->module.find_method("forward"))
    ThrowInputError("{}: the TorchScript module has no forward method", options.path);
  for (Category c : kAllCategories)
    impl_->priors[CategoryId(c)] = ToTensor(options.priors[CategoryId(c)]);
}

TorchscriptEstimator::~TorchscriptEstimator() = default;

std::string TorchscriptEstimator::Name() const { return "torchscript:" + impl_->options.path; }

std::vector<PoseEstimate> TorchscriptEstimator::Estimate(const std::vector<ObjectSample>& batch) {
  torch::NoGradGuard no_grad;
  std::vector<PoseEstimate> result(batch.size());
  for (size_t i = 0; i < batch.size(); ++i) {
    const ObjectSample& s = batch[i];
    const std::string where = fmt::format("{}: frame {} instance {} ({})", impl_->options.path,
                                          s.frame, s.instance, CategoryName(s.category));
    std::vector<torch::jit::IValue> inputs = {
        ToTensor(s.points), torch::tensor(static_cast<int64_t>(CategoryId(s.category))),
        impl_->priors[CategoryId(s.category)]};
    torch::jit::IValue out;
    try {
      out = impl_->module.forward(inputs);
    } catch (const std::exception& e) {
      std::string what = e.what();
      ThrowInputError("{}: the model raised: {}", where, what.substr(0, what.find('\n')));
    }
    if (!out.isTuple())
      ThrowInputError("{}: forward must return a tuple (R, t, s) or (R, t, s, score), got {}",
                      where, out.tagKind());
    const auto& elements = out.toTupleRef().elements();
    if (elements.size() != 3 && elements.size() != 4)
      ThrowInputError("{}: forward returned a tuple of {} (need (R, t, s) or (R, t, s, score))",
                      where, elements.size());
    for (size_t k = 0; k < elements.size(); ++k)
      if (!elements[k].isTensor())
        ThrowInputError("{}: output {} of forward is a {}, not a tensor", where, k,
                        elements[k].tagKind());
    const std::vector<double> R = Values(elements[0].toTensor(), {3, 3}, "R", where);
    const std::vector<double> t = Values(elements[1].toTensor(), {3}, "t", where);
    const std::vector<double> sz = Values(elements[2].toTensor(), {3}, "s", where);
    double score = 1.0;
    if (elements.size() == 4) score = Values(elements[3].toTensor(), {}, "score", where)[0];
    PoseEstimate& e = result[i];
    Mat3d rot;
    for (int k = 0; k < 9; ++k) rot(k / 3, k % 3) = R[k];
    e.box.camera_from_object.R = rot;
    e.box.camera_from_object.t = Vec3d(t[0], t[1], t[2]);
    e.box.size = Vec3d(sz[0], sz[1], sz[2]);
    e.score = score;
    e.ok = true;
    if (!rot.allFinite() || !e.box.camera_from_object.t.allFinite() || !e.box.size.allFinite() ||
        !std::isfinite(score)) {
      e.ok = false;
      e.failure = "non-finite estimate";
      continue;
    }
    const double ortho = (rot.transpose() * rot - Mat3d::Identity()).norm();
    if (ortho > 1e-3 || rot.determinant() < 0)
      ThrowInputError("{}: R is not a rotation (|R^T R - I| = {:.3g}, det = {:.3g})", where, ortho,
                      rot.determinant());
    if ((e.box.size.array() <= 0).any())
      ThrowInputError("{}: s must be positive (got {}, {}, {})", where, sz[0], sz[1], sz[2]);
  }
  return result;
}

}  // namespace rbpsim::pose
