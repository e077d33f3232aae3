#include "pose/ranger.h"

#include <cmath>

#include "core/error.h"

namespace rbpsim::pose {

void RangerOptions::Check() const {
  if (!(lr > 0)) ThrowInputError("ranger: lr must be > 0, got {}", lr);
  if (!(alpha >= 0 && alpha <= 1))
    ThrowInputError("ranger: alpha must be in [0, 1], got {}", alpha);
  if (k < 1) ThrowInputError("ranger: k must be >= 1, got {}", k);
  if (!(beta1 >= 0 && beta1 < 1 && beta2 >= 0 && beta2 < 1))
    ThrowInputError("ranger: betas must be in [0, 1)");
  if (!(eps > 0)) ThrowInputError("ranger: eps must be > 0, got {}", eps);
  if (!(weight_decay >= 0)) ThrowInputError("ranger: weight_decay must be >= 0");
}

Ranger::Ranger(std::vector<torch::Tensor> params, const RangerOptions& options)
    : options_(options), params_(std::move(params)), state_(params_.size()) {
  options_.Check();
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < params_.size(); ++i) {
    state_[i].exp_avg = torch::zeros_like(params_[i]);
    state_[i].exp_avg_sq = torch::zeros_like(params_[i]);
    state_[i].slow = params_[i].detach().clone();
  }
}

void Ranger::ZeroGrad() {
  for (auto& p : params_) {
    if (p.grad().defined()) p.mutable_grad().zero_();
  }
}

void Ranger::Step(double lr) {
  torch::NoGradGuard no_grad;
  const double b1 = options_.beta1, b2 = options_.beta2;
  const double n_sma_max = 2.0 / (1.0 - b2) - 1.0;
  for (size_t i = 0; i < params_.size(); ++i) {
    torch::Tensor& p = params_[i];
    if (!p.grad().defined()) continue;
    State& s = state_[i];
    torch::Tensor g = p.grad();
    if (options_.use_gc && g.dim() > 1) {
      std::vector<int64_t> dims;
      for (int64_t d = 1; d < g.dim(); ++d) dims.push_back(d);
      g = g - g.mean(dims, /*keepdim=*/true);
    }
    ++s.step;
    s.exp_avg_sq.mul_(b2).addcmul_(g, g, 1.0 - b2);
    s.exp_avg.mul_(b1).add_(g, 1.0 - b1);
    const double step = static_cast<double>(s.step);
    const double b2t = std::pow(b2, step);
    const double n_sma = n_sma_max - 2.0 * step * b2t / (1.0 - b2t);
    torch::Tensor update;
    double step_size;
    if (n_sma > options_.n_sma_threshold) {
      step_size = std::sqrt((1 - b2t) * (n_sma - 4) / (n_sma_max - 4) * (n_sma - 2) / n_sma *
                            n_sma_max / (n_sma_max - 2)) /
                  (1 - std::pow(b1, step));
      update = s.exp_avg / (s.exp_avg_sq.sqrt() + options_.eps);
    } else {
      step_size = 1.0 / (1 - std::pow(b1, step));
      update = s.exp_avg.clone();
    }
    if (options_.weight_decay != 0) update.add_(p, options_.weight_decay);
    p.add_(update, -step_size * lr);
    if (s.step % options_.k == 0) {
      s.slow.add_(p - s.slow, options_.alpha);
      p.copy_(s.slow);
    }
  }
}

void Ranger::Save(torch::serialize::OutputArchive& archive) const {
  for (size_t i = 0; i < state_.size(); ++i) {
    const std::string key = std::to_string(i);
    archive.write(key + ".exp_avg", state_[i].exp_avg);
    archive.write(key + ".exp_avg_sq", state_[i].exp_avg_sq);
    archive.write(key + ".slow", state_[i].slow);
    archive.write(key + ".step", torch::tensor(state_[i].step, torch::kLong));
  }
}

void Ranger::Load(torch::serialize::InputArchive& archive, const std::string& where) {
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < state_.size(); ++i) {
    const std::string key = std::to_string(i);
    auto read = [&](const std::string& name, torch::Tensor& into) {
      torch::Tensor t;
      if (!archive.try_read(key + "." + name, t)) {
        ThrowInputError("{}: optimizer state lacks \"{}.{}\"", where, key, name);
      }
      if (t.sizes() != into.sizes()) {
        ThrowInputError("{}: optimizer state \"{}.{}\" has the wrong shape", where, key, name);
      }
      into.copy_(t);
    };
    read("exp_avg", state_[i].exp_avg);
    read("exp_avg_sq", state_[i].exp_avg_sq);
    read("slow", state_[i].slow);
    torch::Tensor step;
    if (!archive.try_read(key + ".step", step))
      ThrowInputError("{}: optimizer state lacks \"{}.step\"", where, key);
    state_[i].step = step.item<int64_t>();
  }
}

}  // namespace rbpsim::pose
