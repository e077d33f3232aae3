// `rbpsim train`: train RBP-Pose (two stages) on on-the-fly synthetic frames
// of a scene suite, resumable (pose/trainer.h; the paper's Sec. 4 and
// shared/design/rbp_pose_reference.md §6).

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <memory>
#include <string>

#include "app/commands.h"
#include "app/train_source.h"
#include "core/cpu_time.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/log.h"
#include "pose/trainer.h"
#include "scene/suite.h"
#include "shapes/priors.h"

namespace rbpsim::app {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop.store(true); }

struct TrainCliOptions {
  std::string suite;
  std::string preset = "cpu";
  int stage = 1;
  int64_t iters = 1000;
  std::string out;
  bool resume = false;
  int batch = 32;
  uint64_t seed = 1;
  int64_t checkpoint_every = 500;
  int64_t val_every = 50;
  int val_size = 32;
  std::string init;
  std::string ablation;   ///< E1..E7
  std::string face;       ///< override: none | dvpb | sprv
  std::string shape_aug;  ///< empty: the ablation row's, else nonlinear
  bool no_consistency = false;
  bool predict_uncertainty = false;
  std::string priors = "assets/priors";
  bool no_prefetch = false;
  bool reference_gcn = false;
  int64_t warmup = 1000;
  double lr = 1e-4;  ///< Ranger's peak learning rate (released: 1e-4)
};

// The paper's Tab. 3 rows as (face branch, consistency, shape augmentation).
void ApplyAblation(const std::string& row, int stage, std::string* aug, pose::TrainOptions* t) {
  struct Row {
    const char* name;
    const char* face;
    bool con;
    const char* aug;
  };
  static const Row rows[] = {{"E1", "none", false, "nonlinear"}, {"E2", "dvpb", false, "nonlinear"},
                             {"E3", "sprv", false, "nonlinear"}, {"E4", "dvpb", true, "nonlinear"},
                             {"E5", "sprv", true, "none"},       {"E6", "sprv", true, "linear"},
                             {"E7", "sprv", true, "nonlinear"}};
  for (const Row& r : rows) {
    if (row != r.name) continue;
    if (stage == 2) {
      t->loss.face = r.face;
      t->loss.consistency = r.con;
    }
    *aug = r.aug;
    return;
  }
  ThrowInputError("--ablation: unknown row \"{}\" (expected E1 .. E7)", row);
}

void RunTrain(TrainCliOptions o) {
  ThreadLimit limit(Globals().threads);
  pose::TrainOptions t;
  t.stage = o.stage;
  t.iters = o.iters;
  t.batch_size = o.batch;
  t.seed = o.seed;
  t.net = pose::NetConfig::FromPreset(o.preset);
  t.checkpoint_every = o.checkpoint_every;
  t.val_every = o.val_every;
  t.threads = limit.threads();
  t.prefetch = !o.no_prefetch;
  t.reference_gcn = o.reference_gcn;
  t.warmup_iters = o.warmup;
  t.lr = o.lr;
  t.init_weights = o.init;
  // Stage 1: pose + shape (Sec. 4); stage 2 adds SPRV and the consistency term.
  t.loss.face = o.stage == 2 ? "sprv" : "none";
  t.loss.consistency = o.stage == 2;
  std::string aug = "nonlinear";
  if (!o.ablation.empty()) ApplyAblation(o.ablation, o.stage, &aug, &t);
  if (!o.face.empty()) t.loss.face = o.face;
  if (o.no_consistency) t.loss.consistency = false;
  t.loss.predict_uncertainty = o.predict_uncertainty;
  if (!o.shape_aug.empty()) aug = o.shape_aug;
  t.augment.shape = shapes::ParseDeformMode(aug);
  if (o.stage == 2 && o.init.empty() && !o.resume &&
      !fs::exists(fs::path(o.out) / "checkpoint.pt")) {
    spdlog::warn(
        "train: stage 2 without --init starts from random weights (pass the stage-1 model.ckpt)");
  }

  scene::Suite suite = scene::LoadSuite(o.suite);
  const shapes::ShapePriors priors = shapes::LoadPriors(o.priors);
  std::vector<pose::CategoryPriorData> prior_data;
  for (Category c : kAllCategories) prior_data.push_back({priors[c].points});

  // Validation: a fixed set from the same distribution under another seed.
  scene::Suite val_suite = suite;
  val_suite.seed = suite.seed ^ 0x5a11'da7e;
  SceneSampleSource val_source(val_suite, 0, t.model_points);
  std::vector<pose::TrainSample> validation = val_source.Next(o.val_size);

  // A requeued job (Slurm --requeue) reruns the same command line: a folder
  // holding a checkpoint resumes from it, bit-exactly (the trainer refuses
  // other options). A run killed before its first checkpoint (SIGKILL, node
  // failure) holds only its options and log: nothing to resume, so it restarts.
  const fs::path out_dir(o.out);
  bool resume = o.resume;
  if (!resume && fs::exists(out_dir / "checkpoint.pt")) {
    resume = true;
    spdlog::info("train: {} holds a checkpoint; resuming from it", o.out);
  } else if (!resume && !fs::exists(out_dir / "model.ckpt") &&
             fs::exists(out_dir / "options.json")) {
    spdlog::warn("train: {} holds a run killed before its first checkpoint; starting it again",
                 o.out);
    fs::remove(out_dir / "log.csv");
    fs::remove(out_dir / "options.json");
  }

  SceneSampleSource source(suite, 0, 1024);
  pose::Trainer trainer(t, std::move(prior_data), &source, std::move(validation));
  spdlog::info("train: stage {} preset {} {} iters batch {} on {}, {} threads -> {}{}", t.stage,
               o.preset, t.iters, t.batch_size, source.Describe(), t.threads, o.out,
               resume ? " (resume)" : "");
  g_stop.store(false);
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
  const pose::TrainSummary s = trainer.Run(o.out, resume, &g_stop);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  fmt::print(
      "{} steps {}..{} ({:.3f} s/step incl. data wait; source {:.1f} samples/s), last loss "
      "{:.4f}{}\n",
      s.interrupted ? "interrupted after" : "trained", s.first_iter, s.last_iter, s.mean_step_s,
      s.samples_per_s_source, s.last.total,
      s.interrupted ? " — checkpoint written, rerun with --resume" : "");
}

}  // namespace

TrainBenchResult MeasureTraining(const std::string& suite_path, int stage, int batch, int steps,
                                 int threads, bool reference_gcn) {
  using Clock = std::chrono::steady_clock;
  ThreadLimit limit(threads);  // the scene source's TBB workers
  TrainBenchResult r;
  r.threads = limit.threads();
  const scene::Suite suite = scene::LoadSuite(suite_path);
  SceneSampleSource source(suite, 0, 1024);
  // Warm-up: the first chunk pays for first-touch allocations and caches
  // (~1.4x the steady per-frame CPU), which a training run pays once.
  std::vector<pose::TrainSample> samples = source.Next(batch);
  const double frames0 = std::stod(source.State());
  const auto t0 = Clock::now();
  const double cpu0_ms = ProcessCpuMs();
  for (pose::TrainSample& s : source.Next(2 * batch)) samples.push_back(std::move(s));
  const double data_s = std::chrono::duration<double>(Clock::now() - t0).count();
  r.samples_per_s = 2 * batch / data_s;
  r.frames_per_s = (std::stod(source.State()) - frames0) / data_s;
  r.source_cpu_s_per_sample = 1e-3 * (ProcessCpuMs() - cpu0_ms) / (2 * batch);

  pose::TrainOptions t;
  t.stage = stage;
  t.threads = limit.threads();  // LibTorch intra-op threads of the step
  t.iters = steps + 1;
  t.batch_size = batch;
  t.loss.face = stage == 2 ? "sprv" : "none";
  t.loss.consistency = stage == 2;
  t.prefetch = false;
  t.progress = false;
  t.reference_gcn = reference_gcn;
  t.val_every = t.checkpoint_every = t.log_every = 1000000;
  const shapes::ShapePriors priors = shapes::LoadPriors("assets/priors");
  std::vector<pose::CategoryPriorData> prior_data;
  for (Category c : kAllCategories) prior_data.push_back({priors[c].points});
  pose::VectorSampleSource fixed(std::move(samples));
  pose::Trainer trainer(t, std::move(prior_data), &fixed, {});
  const fs::path dir = fs::temp_directory_path() / fmt::format("rbpsim_train_bench_{}", ::getpid());
  fs::remove_all(dir);
  std::vector<double> times, cpu_times;
  double cpu_ms = ProcessCpuMs();
  trainer.Run(dir.string(), false, nullptr, [&](const pose::StepRecord& s) {
    const double now = ProcessCpuMs();
    if (s.iter > 1) {
      times.push_back(s.step_s);
      cpu_times.push_back(1e-3 * (now - cpu_ms));
    }
    cpu_ms = now;
  });
  fs::remove_all(dir);
  std::sort(times.begin(), times.end());
  r.step_s = times[times.size() / 2];
  r.step_s_min = times.front();
  r.step_cpu_s_min = *std::min_element(cpu_times.begin(), cpu_times.end());
  return r;
}

void AddTrainCommand(CLI::App& app) {
  auto o = std::make_shared<TrainCliOptions>();
  CLI::App* cmd = app.add_subcommand("train", kTrainSummary);
  cmd->add_option("--suite", o->suite, "Scene suite YAML (scenes/train.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--preset", o->preset, "Network preset: cpu or paper")->capture_default_str();
  cmd->add_option("--stage", o->stage, "1: pose + shape losses; 2: + SPRV and consistency")
      ->capture_default_str()
      ->check(CLI::IsMember({1, 2}));
  cmd->add_option("--iters", o->iters, "Steps of this stage")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", o->out, "Output folder (checkpoint.pt, model.ckpt, log.csv)")
      ->required();
  cmd->add_flag("--resume", o->resume,
                "Continue the run in --out from its checkpoint (bit-exact); implied when --out "
                "holds checkpoint.pt, so a requeued job resumes with the same command line");
  cmd->add_option("--batch", o->batch, "Batch size")
      ->capture_default_str()
      ->check(CLI::Range(2, 4096));
  cmd->add_option("--seed", o->seed, "Training seed (augmentation, pooling, dropout, init)")
      ->capture_default_str();
  cmd->add_option("--checkpoint-every", o->checkpoint_every, "Checkpoint every K steps")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--val-every", o->val_every, "Validation errors every K steps")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--val-size", o->val_size, "Validation samples")
      ->capture_default_str()
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--warmup", o->warmup, "Warm-up steps (released: 1000)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  // A short CPU schedule (thousands of steps, not the released 225k) can take a higher peak.
  cmd->add_option("--lr", o->lr, "Peak learning rate (released: 1e-4)")
      ->capture_default_str()
      ->check(CLI::Range(1e-7, 1.0));
  cmd->add_option("--init", o->init, "Stage 2: the stage-1 model.ckpt (face branch re-initialised)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--ablation", o->ablation,
                  "Paper Tab. 3 row E1..E7 (face branch, consistency, shape aug.)");
  cmd->add_option("--face", o->face, "Override the face branch: none, dvpb, sprv");
  cmd->add_option(
      "--shape-aug", o->shape_aug,
      "Shape augmentation: none, linear, nonlinear (default: nonlinear, or the --ablation row's)");
  cmd->add_flag("--no-consistency", o->no_consistency,
                "Stage 2 without the consistency loss (Eq. 6)");
  cmd->add_flag("--predict-uncertainty", o->predict_uncertainty,
                "Eq. 5 with the vote heads' log-variance (the released code zeroes it)");
  cmd->add_option("--priors", o->priors, "Shape priors folder")->capture_default_str();
  cmd->add_flag("--no-prefetch", o->no_prefetch, "Produce each batch on the training thread");
  cmd->add_flag("--reference-gcn", o->reference_gcn,
                "Train through the reference 3D-GCN modules (default: fused layers with "
                "hand-written backward; same gradients, faster)");
  cmd->callback([o] { RunTrain(*o); });
}

}  // namespace rbpsim::app
