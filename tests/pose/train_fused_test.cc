// The trainer's 3D-GCN path switch (TrainOptions::reference_gcn): a run
// trained through the reference modules resumes through the fused layers
// (same checkpoint, same parameter names), and continues as the reference
// run would, up to float rounding.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/category.h"
#include "core/draw_vector.h"
#include "core/rng.h"
#include "pose/trainer.h"
#include "testing/temp_dir.h"

namespace rbpsim::pose {
namespace {
namespace fs = std::filesystem;

// Random clouds in a 10 cm cube at 0.8 m with an identity pose: enough for
// every loss of stage 1 to be finite (the values do not matter here).
std::vector<TrainSample> RandomSamples(int count, int n) {
  Rng rng(31);
  std::vector<TrainSample> out;
  for (int i = 0; i < count; ++i) {
    TrainSample s;
    s.object.category = kAllCategories[i % kAllCategories.size()];
    Box9D box;
    box.size = MeanSizeReal(s.object.category);
    box.camera_from_object = Pose::FromRt(Mat3d::Identity(), Vec3d(0, 0, 0.8));
    s.object.gt = box;
    s.object.points.resize(n, 3);
    s.object.nocs.resize(n, 3);
    s.model.resize(64, 3);
    for (int j = 0; j < n; ++j) {
      const Vec3d q = DrawVector<3>([&] { return rng.Uniform(-0.05, 0.05); });
      s.object.points.row(j) = (q + Vec3d(0, 0, 0.8)).cast<float>().transpose();
      s.object.nocs.row(j) = (q / box.size.norm() + Vec3d::Constant(0.5)).cast<float>().transpose();
    }
    for (int j = 0; j < 64; ++j)
      s.model.row(j) =
          DrawVector<3>([&] { return rng.Uniform(-0.3, 0.3); }).cast<float>().transpose();
    out.push_back(s);
  }
  return out;
}

std::vector<CategoryPriorData> RandomPriors(int m) {
  Rng rng(32);
  std::vector<CategoryPriorData> p(kAllCategories.size());
  for (auto& d : p) {
    d.points.resize(m, 3);
    for (int j = 0; j < m; ++j)
      d.points.row(j) =
          DrawVector<3>([&] { return rng.Uniform(-0.4, 0.4); }).cast<float>().transpose();
  }
  return p;
}

TEST(TrainFused, ReferenceRunResumesThroughFusedLayers) {
  TrainOptions o;
  o.net = NetConfig::Cpu();
  o.net.preset = "custom";
  o.net.num_points = o.net.prior_points = 128;
  o.batch_size = 4;
  o.iters = 6;
  o.warmup_iters = 0;
  o.lr = 1e-3;
  o.augment = AugmentOptions::None();
  o.model_points = 64;
  o.val_every = o.checkpoint_every = 1000000;
  o.progress = false;
  o.prefetch = false;
  o.reference_gcn = true;
  const fs::path base = ::rbpsim::testing::FreshTempDir("rbpsim_train_fused_resume");
  std::vector<float> straight, at3;
  {
    VectorSampleSource source(RandomSamples(8, 160));
    Trainer t(o, RandomPriors(o.net.prior_points), &source, {});
    t.Run((base / "a").string(), false);
    straight = t.FlatState();
  }
  {
    VectorSampleSource source(RandomSamples(8, 160));
    Trainer t(o, RandomPriors(o.net.prior_points), &source, {});
    std::atomic<bool> stop{false};
    t.Run((base / "b").string(), false, &stop, [&](const StepRecord& r) {
      if (r.iter == 3) stop = true;
    });
    at3 = t.FlatState();
  }
  TrainOptions fused = o;
  fused.reference_gcn = false;
  VectorSampleSource source(RandomSamples(8, 160));
  Trainer t(fused, RandomPriors(o.net.prior_points), &source, {});
  std::vector<double> losses;
  const TrainSummary s = t.Run((base / "b").string(), true, nullptr,
                               [&](const StepRecord& r) { losses.push_back(r.total); });
  EXPECT_EQ(s.first_iter, 4);
  EXPECT_EQ(s.last_iter, 6);
  for (double l : losses) EXPECT_TRUE(std::isfinite(l));
  const std::vector<float> resumed = t.FlatState();
  ASSERT_EQ(resumed.size(), straight.size());
  // Three steps on another rounding path: the weights end where the reference
  // run's do, up to a small fraction of how far those three steps moved them.
  double moved = 0, apart = 0;
  for (size_t i = 0; i < resumed.size(); ++i) {
    moved += std::pow(double(straight[i]) - at3[i], 2);
    apart += std::pow(double(resumed[i]) - straight[i], 2);
  }
  std::printf("steps 4-6 moved the state by %.4g; fused vs reference resume differ by %.3g\n",
              std::sqrt(moved), std::sqrt(apart));
  EXPECT_GT(moved, 0);
  EXPECT_LT(std::sqrt(apart), 1e-2 * std::sqrt(moved));
  fs::remove_all(base);
}

}  // namespace
}  // namespace rbpsim::pose
