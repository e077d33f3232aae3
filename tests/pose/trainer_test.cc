// The trainer (pose/trainer.h): the learning-rate schedule, overfitting 8
// samples (pose losses, and every stage-2 loss), and bit-exact resume from the
// exit and from a periodic checkpoint, refused for other shape priors.

#include "pose/trainer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "core/category.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/rng.h"
#include "testing/temp_dir.h"
#include "testing/train_log_text.h"
#include "testing/train_samples.h"

namespace rbpsim::pose {
namespace {

namespace fs = std::filesystem;
using testing::BoxPriors;
using testing::BoxSample;
using testing::FreshTempDir;
using testing::LogWithoutTimings;
using testing::TinyNet;

TEST(Schedule, WarmupFlatCosine) {
  TrainOptions o;
  o.iters = 10000;
  o.warmup_iters = 1000;
  EXPECT_NEAR(Trainer::LrFactor(o, 0), 0.001, 1e-12);
  EXPECT_NEAR(Trainer::LrFactor(o, 500), 0.001 * 0.5 + 0.5, 1e-12);
  EXPECT_NEAR(Trainer::LrFactor(o, 1000), 1.0, 1e-12);
  EXPECT_NEAR(Trainer::LrFactor(o, 7200), 1.0, 1e-12);
  EXPECT_NEAR(Trainer::LrFactor(o, 8600), 0.5, 1e-9);
  EXPECT_LT(Trainer::LrFactor(o, 9999), 1e-6);
}

TrainOptions OverfitOptions() {
  TrainOptions o;
  o.net = TinyNet();
  o.batch_size = 8;
  o.iters = 250;
  o.lr = 3e-3;
  o.warmup_iters = 0;
  o.anneal_point = 0.5;
  o.augment = AugmentOptions::None();
  // The pose losses only: the NOCS assignment of the shape branch needs far
  // more steps than a CI test has (its terms are checked for values and
  // gradients above), and it would dominate the loss ratio.
  o.loss.shape_losses = false;
  o.model_points = 128;
  o.val_every = 1000000;
  o.checkpoint_every = 1000000;
  o.progress = false;
  o.pool = PoolMode::kStrided;
  return o;
}

std::vector<TrainSample> EightSamples() {
  Rng rng(99);
  std::vector<TrainSample> s;
  for (int i = 0; i < 8; ++i) s.push_back(BoxSample(kAllCategories[i % 6], 128, rng));
  return s;
}

TEST(Trainer, OverfitsEightSamples) {
  const TrainOptions o = OverfitOptions();
  VectorSampleSource source(EightSamples());
  Trainer trainer(o, BoxPriors(o.net.prior_points), &source, EightSamples());
  const fs::path dir = FreshTempDir("rbpsim_train_overfit");
  double first = 0, last = 0;
  StepRecord last_rec;
  trainer.Run(dir.string(), false, nullptr, [&](const StepRecord& r) {
    if (r.iter == 1) first = r.total;
    last = r.total;
    last_rec = r;
  });
  for (const auto& [name, v] : last_rec.terms) std::printf("  %s %.5f\n", name.c_str(), v);
  const StepRecord v = trainer.Validate();
  std::printf("overfit: loss %.4f -> %.4f, rotation error %.2f deg, translation %.2f cm\n", first,
              last, v.val_rot_deg, v.val_trans_cm);
  EXPECT_LT(last, first / 10);
  EXPECT_LT(v.val_rot_deg, 5.0);
  fs::remove_all(dir);
}

TEST(Trainer, OverfitsEightSamplesWithEveryLoss) {
  // Stage 2's loss set: pose, shape prior, SPRV (Eq. 4-5, with the log-variance) and the
  // consistency term (Eq. 6).
  TrainOptions o = OverfitOptions();
  o.stage = 2;
  o.loss.shape_losses = true;
  o.loss.face = "sprv";
  o.loss.consistency = true;
  o.loss.predict_uncertainty = true;
  // 120 iterations reached 4.1 deg on one CPU and 5.4 on another (BLAS kernels differ);
  // 200 reach 3.0 deg, a margin that does not hang on the machine.
  o.iters = 200;
  VectorSampleSource source(EightSamples());
  Trainer trainer(o, BoxPriors(o.net.prior_points), &source, EightSamples());
  const fs::path dir = FreshTempDir("rbpsim_train_overfit_all");
  StepRecord first, last;
  trainer.Run(dir.string(), false, nullptr, [&](const StepRecord& r) {
    if (r.iter == 1) first = r;
    last = r;
  });
  for (size_t i = 0; i < last.terms.size(); ++i)
    std::printf("  %s %.5f -> %.5f\n", last.terms[i].first.c_str(), first.terms[i].second,
                last.terms[i].second);
  const StepRecord v = trainer.Validate();
  std::printf(
      "overfit (all losses): loss %.4f -> %.4f, rotation error %.2f deg, translation %.2f cm\n",
      first.total, last.total, v.val_rot_deg, v.val_trans_cm);
  // The NOCS correspondence (soft assignment over the prior), the mask and the
  // rotation confidences converge far more slowly than a CI test can wait: the
  // total must fall 3x, the pose, SPRV and consistency terms together 10x.
  const std::set<std::string> slow = {"corr", "entropy", "point_mask", "r_con"};
  double fast_first = 0, fast_last = 0;
  for (size_t i = 0; i < last.terms.size(); ++i) {
    if (slow.count(last.terms[i].first)) continue;
    fast_first += first.terms[i].second;
    fast_last += last.terms[i].second;
  }
  EXPECT_LT(last.total, first.total / 3);
  EXPECT_LT(fast_last, fast_first / 10);
  EXPECT_LT(v.val_rot_deg, 5.0);
  fs::remove_all(dir);
}

TEST(Trainer, ResumeReproducesUninterruptedRun) {
  TrainOptions o = OverfitOptions();
  o.iters = 8;
  o.batch_size = 4;
  o.warmup_iters = 3;
  o.pool = PoolMode::kRandom;
  o.augment = AugmentOptions();  // all augmentations on
  o.augment.p_shape = o.augment.p_noise = o.augment.p_rigid = 0.5;
  o.augment.shape = shapes::DeformMode::kLinear;
  o.loss.shape_losses = true;
  o.loss.face = "sprv";
  o.loss.consistency = true;
  o.checkpoint_every = 100;
  const fs::path base = FreshTempDir("rbpsim_train_resume");
  std::vector<float> straight;
  {
    VectorSampleSource source(EightSamples());
    Trainer t(o, BoxPriors(o.net.prior_points), &source, {});
    t.Run((base / "a").string(), false);
    straight = t.FlatState();
  }
  {
    VectorSampleSource source(EightSamples());
    Trainer t(o, BoxPriors(o.net.prior_points), &source, {});
    std::atomic<bool> stop{false};
    const TrainSummary s = t.Run((base / "b").string(), false, &stop, [&](const StepRecord& r) {
      if (r.iter == 3) stop = true;
    });
    EXPECT_TRUE(s.interrupted);
    EXPECT_EQ(s.last_iter, 3);
    EXPECT_NE(t.FlatState(), straight);
  }
  {
    VectorSampleSource source(EightSamples());
    Trainer t(o, BoxPriors(o.net.prior_points), &source, {});
    const TrainSummary s = t.Run((base / "b").string(), true);
    EXPECT_EQ(s.first_iter, 4);
    EXPECT_EQ(s.last_iter, 8);
    const std::vector<float> resumed = t.FlatState();
    ASSERT_EQ(resumed.size(), straight.size());
    EXPECT_TRUE(resumed == straight) << "resumed weights differ from the uninterrupted run";
  }
  // The logs agree on every loss column (timings differ).
  const auto losses = [](const fs::path& csv) { return LogWithoutTimings(ReadFile(csv)); };
  EXPECT_EQ(losses(base / "a" / "log.csv").size(), 9u);  // header and 8 steps
  EXPECT_EQ(losses(base / "a" / "log.csv"), losses(base / "b" / "log.csv"));
  // Options that differ refuse to resume.
  {
    TrainOptions other = o;
    other.lr = 1e-3;
    VectorSampleSource source(EightSamples());
    Trainer t(other, BoxPriors(o.net.prior_points), &source, {});
    EXPECT_THROW(t.Run((base / "b").string(), true), InputError);
    EXPECT_THROW(t.Run((base / "a").string(), false), InputError);  // not empty, no --resume
  }
  fs::remove_all(base);
}

// A run killed (no exit checkpoint) after a PERIODIC checkpoint, written while
// the prefetch thread was already producing the next batch, with validation
// passes before it and a checkpoint step that is not a multiple of the
// Lookahead period k = 6: the resume must still match the uninterrupted run.
TEST(Trainer, ResumeFromPeriodicCheckpointReproducesUninterruptedRun) {
  TrainOptions o = OverfitOptions();
  o.iters = 14;
  o.batch_size = 4;
  o.warmup_iters = 4;
  o.pool = PoolMode::kRandom;
  o.augment = AugmentOptions();
  o.augment.p_shape = o.augment.p_noise = o.augment.p_rigid = 0.5;
  o.augment.shape = shapes::DeformMode::kLinear;
  o.loss.shape_losses = true;
  o.checkpoint_every = 5;
  o.val_every = 3;
  o.prefetch = true;
  ASSERT_NE(o.checkpoint_every % o.lookahead_k, 0);
  const fs::path base = FreshTempDir("rbpsim_train_resume_periodic");
  std::vector<float> straight;
  {
    VectorSampleSource source(EightSamples());
    Trainer t(o, BoxPriors(o.net.prior_points), &source, EightSamples());
    t.Run((base / "a").string(), false);
    straight = t.FlatState();
  }
  {
    // Snapshot the folder at step 7 (checkpoint of step 5, log rows to 7): what
    // SIGKILL at that moment leaves behind.
    VectorSampleSource source(EightSamples());
    Trainer t(o, BoxPriors(o.net.prior_points), &source, EightSamples());
    std::atomic<bool> stop{false};
    t.Run((base / "b").string(), false, &stop, [&](const StepRecord& r) {
      if (r.iter != 7) return;
      fs::copy(base / "b", base / "c", fs::copy_options::recursive);
      stop = true;
    });
  }
  {
    VectorSampleSource source(EightSamples());
    Trainer t(o, BoxPriors(o.net.prior_points), &source, EightSamples());
    const TrainSummary s = t.Run((base / "c").string(), true);
    EXPECT_EQ(s.first_iter, 6);
    EXPECT_EQ(s.last_iter, 14);
    const std::vector<float> resumed = t.FlatState();
    ASSERT_EQ(resumed.size(), straight.size());
    EXPECT_TRUE(resumed == straight) << "resumed weights differ from the uninterrupted run";
  }
  const auto losses = [](const fs::path& csv) { return LogWithoutTimings(ReadFile(csv)); };
  EXPECT_EQ(losses(base / "a" / "log.csv").size(), 15u);  // header and 14 steps
  EXPECT_EQ(losses(base / "a" / "log.csv"), losses(base / "c" / "log.csv"));
  fs::remove_all(base);
}

// The shape priors are an input of every step but not an option: a run
// resumed after assets/priors was rebuilt continued on other inputs and lost
// bit-exactness silently (a stage-1 run resumed at iter 200 drifted from the
// original by 0.1-1% in loss). The checkpoint stores them; other ones are refused.
TEST(Trainer, ResumeRefusesOtherShapePriors) {
  TrainOptions o = OverfitOptions();
  o.iters = 4;
  o.batch_size = 4;
  o.loss.shape_losses = true;
  const fs::path dir = FreshTempDir("rbpsim_train_resume_priors");
  {
    VectorSampleSource source(EightSamples());
    Trainer t(o, BoxPriors(o.net.prior_points), &source, {});
    std::atomic<bool> stop{false};
    t.Run(dir.string(), false, &stop, [&](const StepRecord& r) { stop = r.iter == 2; });
  }
  const std::string log_before = ReadFile(dir / "log.csv");
  {
    auto other = BoxPriors(o.net.prior_points);
    other[3].points.row(7) *= 1.001f;  // one point of one category, slightly moved
    VectorSampleSource source(EightSamples());
    Trainer t(o, std::move(other), &source, {});
    EXPECT_THROW(t.Run(dir.string(), true), InputError);
  }
  EXPECT_EQ(ReadFile(dir / "log.csv"), log_before);  // a refused resume leaves the run as it was
  {
    VectorSampleSource source(EightSamples());
    Trainer t(o, BoxPriors(o.net.prior_points), &source, {});
    EXPECT_EQ(t.Run(dir.string(), true).last_iter, 4);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rbpsim::pose
