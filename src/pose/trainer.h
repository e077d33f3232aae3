#pragma once
// RBP-Pose training loop (rbp_pose_reference.md §6; paper Sec. 4
// "Implementation Details"): Ranger, warm-up → flat → cosine schedule,
// gradient clipping, the two stages, a CSV log, checkpoints, and bit-exact
// resume.
//
// Determinism: step s draws all of its randomness from Rng::Derive(seed, {s,
// ...}) (augmentation, point resampling, pooling subsets) and re-seeds
// LibTorch's generator (dropout) from it, so the state of a run after step s
// is the network, the optimizer, s and the sample source's State(); a
// checkpoint stores exactly these, which makes --resume reproduce an
// uninterrupted run bit for bit (same thread count: the float reductions of
// LibTorch depend on it).
//
// Output folder:
//   checkpoint.pt  training state (weights, buffers, Ranger state, shape priors, JSON
//                  meta), atomic; a resume refuses other priors than the run's
//   model.ckpt     the network alone (pose::SaveCheckpoint; LoadWeights reads it)
//   log.csv        one row per step: lr, total and every loss term, grad norm,
//                  step and data-wait seconds; validation errors every val_every steps
//   options.json   the options of the run (a resume must match them)

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/category.h"
#include "pose/augment.h"
#include "pose/net_config.h"
#include "pose/pool_subset.h"
#include "pose/sample_source.h"

namespace rbpsim::pose {

// Torch-free mirrors of the loss and optimiser settings (losses.h / ranger.h
// hold the torch side), so src/app can fill them without torch headers.
struct TrainLossSettings {
  double lambda_pose = 8.0, lambda_shape = 10.0, lambda_sprv = 3.0, lambda_con = 1.0,
         lambda0 = 0.01;
  std::string face = "none";  ///< none | dvpb | sprv
  bool consistency = false;
  bool shape_losses = true;
  bool predict_uncertainty = false;  ///< Eq. 5 log-variance from the vote heads (released: off)
};

struct TrainOptions {
  int stage = 1;         ///< 1: pose + shape losses; 2: + SPRV and consistency (Eq. 9)
  int64_t iters = 1000;  ///< steps of this stage (the schedule spans them)
  int batch_size = 32;
  uint64_t seed = 1;
  NetConfig net = NetConfig::Cpu();
  PoolMode pool = PoolMode::kRandom;  ///< training pooling subsets (validation uses kStrided)
  TrainLossSettings loss;
  AugmentOptions augment;
  // Ranger and schedule (released defaults).
  double lr = 1e-4, alpha = 0.5, beta1 = 0.95, beta2 = 0.999, eps = 1e-5;
  int lookahead_k = 6;
  int64_t warmup_iters = 1000;  ///< linear warm-up from warmup_factor · lr
  double warmup_factor = 0.001;
  double anneal_point = 0.72;  ///< cosine from this fraction of iters to 0
  double grad_clip = 5.0;
  int min_valid_points = 16;  ///< a sample with fewer object points is replaced in the batch
  int model_points = 512;     ///< M' model points per sample for the Chamfer term
  // Bookkeeping.
  int64_t checkpoint_every = 500;
  int64_t val_every = 50;
  int64_t log_every = 10;  ///< non-TTY progress lines
  bool progress = true;    ///< progress bar on a TTY (stderr)
  int threads = 0;         ///< LibTorch intra-op threads; 0 = leave as is
  bool prefetch = true;    ///< produce batch s+1 on a second thread during step s
  /// Train through the reference 3D-GCN modules instead of the fused layers with
  /// hand-written backward (same values and gradients up to float rounding; a
  /// cross-check). Not part of ToJson: a run may resume on either path.
  bool reference_gcn = false;
  std::string
      init_weights;  ///< stage 2: stage-1 model.ckpt / checkpoint.pt (face branch re-initialised)
  void Check() const;
  /// The options that must agree between a run and its resume.
  std::string ToJson() const;
};

/// Everything the shapes module knows about a category that training needs.
struct CategoryPriorData {
  Points3f points;  ///< {M,3} centred NOCS shape prior (M = net.prior_points)
};

struct StepRecord {
  int64_t iter = 0;  ///< 1-based step number
  double lr = 0;
  double total = 0;
  std::vector<std::pair<std::string, double>> terms;
  double grad_norm = 0;
  double step_s = 0, data_wait_s = 0;
  double forward_s = 0, backward_s = 0,
         optim_s = 0;    ///< parts of step_s (forward includes the losses)
  bool skipped = false;  ///< non-finite loss: no update
  // Validation (when computed at this step; else NaN).
  double val_rot_deg = -1, val_trans_cm = -1, val_size_cm = -1;
};

struct TrainSummary {
  int64_t first_iter = 0, last_iter = 0;  ///< steps run in this call
  bool interrupted = false;
  double mean_step_s = 0;
  double samples_per_s_source = 0;  ///< production rate of the sample source (+ augmentation)
  StepRecord last;
};

class Trainer {
 public:
  /// `priors`: one per category (kNumCategories), net.prior_points rows or a
  /// multiple (then every k-th row is used). `validation`: a fixed set of
  /// samples (not augmented) scored every val_every steps; may be empty.
  Trainer(const TrainOptions& options, std::vector<CategoryPriorData> priors, SampleSource* source,
          std::vector<TrainSample> validation);
  ~Trainer();

  /// Fresh run into `out_dir` (must not hold a run's files) or, with `resume`,
  /// continue from out_dir/checkpoint.pt (options must match; InputError
  /// otherwise). Runs until options.iters, or until `*stop` becomes true
  /// (checked between steps), then writes a checkpoint. `on_step` (optional)
  /// sees every step.
  TrainSummary Run(const std::string& out_dir, bool resume, const std::atomic<bool>* stop = nullptr,
                   const std::function<void(const StepRecord&)>& on_step = {});

  /// Validation errors of the current network on `validation` (mean rotation
  /// error in degrees with the symmetry rules of eval, translation and size in cm).
  StepRecord Validate();
  /// All parameters and buffers, flattened (tests compare runs with it).
  std::vector<float> FlatState() const;
  int64_t iteration() const;
  /// Learning-rate factor of the schedule at 0-based step `it` (tests).
  static double LrFactor(const TrainOptions& options, int64_t it);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rbpsim::pose
