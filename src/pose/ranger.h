#pragma once
// Ranger (RAdam + Lookahead + gradient centralisation), the optimiser of the
// released RBP-Pose code (tools/torch_utils/solver/ranger2020.py, after
// Wright's Ranger2020). Defaults are the released ones (rbp_pose_reference.md §6).
//
// [Reference] Liu et al., "On the Variance of the Adaptive Learning Rate and
// Beyond" (RAdam, ICLR 2020); Zhang et al., "Lookahead Optimizer: k steps
// forward, 1 step back" (NeurIPS 2019); Yong et al., "Gradient
// Centralization" (ECCV 2020).
//
// Per parameter p with gradient g (float32):
//   g ← g − mean(g over all dims but 0)     (tensors with dim > 1; gc_loc = True)
//   m ← β1 m + (1−β1) g;  v ← β2 v + (1−β2) g²;  step += 1
//   ρ∞ = 2/(1−β2) − 1;  ρ = ρ∞ − 2 step β2^step / (1−β2^step)
//   ρ > 5: p ← p − lr · r/(1−β1^step) · m/(√v + eps), r = √((1−β2^step)(ρ−4)(ρ−2)ρ∞ /
//   ((ρ∞−4)(ρ∞−2)ρ)) else:  p ← p − lr/(1−β1^step) · m every k steps: slow ← slow + α (p − slow); p
//   ← slow

#include <torch/torch.h>

#include <string>
#include <vector>

namespace rbpsim::pose {

struct RangerOptions {
  double lr = 1e-4;
  double alpha = 0.5;  ///< Lookahead interpolation
  int k = 6;           ///< Lookahead period
  double n_sma_threshold = 5.0;
  double beta1 = 0.95, beta2 = 0.999;
  double eps = 1e-5;
  double weight_decay = 0.0;
  bool use_gc = true;  ///< gradient centralisation on every tensor with dim > 1
  void Check() const;
};

class Ranger {
 public:
  Ranger(std::vector<torch::Tensor> params, const RangerOptions& options);
  /// One update with learning rate `lr` (the schedule's value); parameters
  /// without a gradient are skipped (their step count does not advance).
  void Step(double lr);
  void ZeroGrad();
  const RangerOptions& options() const { return options_; }

  /// State tensors for checkpointing: per parameter "i.exp_avg", "i.exp_avg_sq",
  /// "i.slow", and "i.step" (int64 scalar).
  void Save(torch::serialize::OutputArchive& archive) const;
  /// Throws InputError naming `where` when a tensor is missing or has the wrong shape.
  void Load(torch::serialize::InputArchive& archive, const std::string& where);

 private:
  struct State {
    int64_t step = 0;
    torch::Tensor exp_avg, exp_avg_sq, slow;
  };
  RangerOptions options_;
  std::vector<torch::Tensor> params_;
  std::vector<State> state_;
};

}  // namespace rbpsim::pose
