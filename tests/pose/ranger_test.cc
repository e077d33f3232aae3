// Ranger (RAdam + gradient centralisation + Lookahead, pose/ranger.h): its
// closed-form first steps, the Lookahead interpolation and the centralised
// update of a matrix.

#include "pose/ranger.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace rbpsim::pose {
namespace {

TEST(Ranger, FirstStepIsMomentumSgdAndLookaheadInterpolates) {
  // Step 1: ρ = 1 ≤ 5, so p ← p − lr/(1−β1) · (1−β1) g = p − lr g.
  RangerOptions o;
  o.lr = 0.1;
  o.k = 2;
  auto p = torch::tensor({1.0f, -2.0f, 3.0f}).requires_grad_(true);
  Ranger opt({p}, o);
  auto loss = (p * torch::tensor({1.0f, 2.0f, 3.0f})).sum();
  loss.backward();
  opt.Step(o.lr);
  EXPECT_TRUE(torch::allclose(p.detach(), torch::tensor({0.9f, -2.2f, 2.7f}), 1e-6, 1e-6));
  // Step 2 (fast) then Lookahead: slow0 + α (fast2 − slow0).
  opt.ZeroGrad();
  (p * torch::tensor({1.0f, 2.0f, 3.0f})).sum().backward();
  // m2 = β1 (1−β1) g + (1−β1) g = (1−β1)(1+β1) g; step size 1/(1−β1²) → fast2 = p1 − lr g.
  const auto fast2 = torch::tensor({0.8f, -2.4f, 2.4f});
  const auto slow0 = torch::tensor({1.0f, -2.0f, 3.0f});
  opt.Step(o.lr);
  EXPECT_TRUE(torch::allclose(p.detach(), slow0 + 0.5 * (fast2 - slow0), 1e-5, 1e-6));
}

TEST(Ranger, CentralisesGradientsOfMatrices) {
  RangerOptions o;
  o.lr = 0.1;
  auto w = torch::zeros({2, 3}).requires_grad_(true);
  Ranger opt({w}, o);
  (w * torch::tensor({{1.0f, 2.0f, 6.0f}, {0.0f, 0.0f, 3.0f}})).sum().backward();
  opt.Step(o.lr);
  // Rows of the update have zero mean: the gradient minus its row mean.
  EXPECT_TRUE(torch::allclose(
      w.detach(), -0.1 * torch::tensor({{-2.0f, -1.0f, 3.0f}, {-1.0f, -1.0f, 2.0f}}), 1e-6, 1e-6));
}

}  // namespace
}  // namespace rbpsim::pose
