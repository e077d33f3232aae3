// `rbpsim eval`: run an estimator over a scene suite or a dataset folder and
// write a report folder (records.jsonl, records.csv, metrics.json, index.html),
// replaced atomically. The loop itself is src/harness (eval_loop.h).

#include <fmt/format.h>

#include <algorithm>
#include <memory>

#include "app/commands.h"
#include "app/progress.h"
#include "core/error.h"
#include "harness/estimators.h"
#include "harness/eval_folder.h"
#include "harness/eval_loop.h"
#include "harness/eval_shard.h"
#include "scene/suite.h"

namespace rbpsim::app {
namespace {

struct EvalOptions {
  std::string suite = "scenes/robustness.yaml";
  std::string data;             ///< dataset folder (BOP or NOCS layout) instead of a suite
  std::string format = "auto";  ///< auto | bop | nocs
  std::string split = "test";
  std::string out = "reports/latest";
  int64_t seed = -1;  ///< -1 = the suite's
  std::string shard;  ///< "I/N": write shard I's eval folder for `rbpsim merge`
  harness::LoopOptions loop;
  harness::EstimatorOptions estimator;
};

void PrintSummary(const harness::EvalRun& run, const eval::Summary& summary,
                  const std::string& out) {
  const eval::Metrics& m = summary.mean;
  const double run_s = run.info.timing.at("run_wall_s");
  fmt::print("{} on {} ({} frames, seed {}): {} objects, {} failures, {:.1f} objects/s\n",
             run.info.estimator, run.info.suite, run.info.num_frames, run.info.seed, m.num_objects,
             m.num_failures, run.records.size() / std::max(run_s, 1e-9));
  fmt::print(
      "IoU25 {:.1f}  IoU50 {:.1f}  IoU75 {:.1f}  | true IoU25 {:.1f}  IoU50 {:.1f}  IoU75 {:.1f}\n",
      m.iou25, m.iou50, m.iou75, m.iou25_true, m.iou50_true, m.iou75_true);
  fmt::print("5deg2cm {:.1f}  5deg5cm {:.1f}  10deg2cm {:.1f}  10deg5cm {:.1f}  10deg10cm {:.1f}\n",
             m.deg5_cm2, m.deg5_cm5, m.deg10_cm2, m.deg10_cm5, m.deg10_cm10);
  fmt::print("rotation median {:.2f} deg, translation median {:.2f} cm; wrote {}\n",
             m.rotation_deg.median, m.translation_cm.median, out);
}

void RunEval(EvalOptions o) {
  if (harness::NeedsLibTorch(o.estimator.name))
    RequireLibTorch(fmt::format("--estimator {}", o.estimator.name));
  o.loop.threads = Globals().threads;
  if (!o.shard.empty()) o.loop.shard = ParseShardFlag(o.shard);
  o.estimator.threads = Globals().threads;
  o.loop.Check();
  o.estimator.Check();
  app::Progress progress("eval", "frames");
  o.loop.progress = [&progress](int done, int total) { progress.Update(done, total); };
  harness::EvalRun run;
  nlohmann::json identity;  // what every shard of this run shares (eval_shard.h)
  if (!o.data.empty()) {
    const harness::DatasetLayout layout = harness::DetectDataLayout(o.data, o.format, o.split);
    std::unique_ptr<PoseEstimator> estimator = harness::MakeEstimator(o.estimator);
    harness::CheckEvalOutput(o.out);
    run = harness::EvaluateDataset(layout, *estimator, o.loop);
    identity = harness::DatasetRunIdentity(layout, o.estimator, o.loop);
  } else {
    scene::Suite suite = scene::LoadSuite(o.suite);
    if (o.seed >= 0) suite.seed = static_cast<uint64_t>(o.seed);
    harness::CheckEvalOutput(o.out);
    std::unique_ptr<PoseEstimator> estimator = harness::MakeEstimator(o.estimator);
    run = harness::EvaluateSuite(suite, *estimator, o.loop);
    identity = harness::SuiteRunIdentity(o.suite, suite, o.estimator, o.loop);
  }
  const eval::Summary summary = o.shard.empty() ? harness::WriteEvalFolder(o.out, run)
                                                : harness::WriteEvalShard(o.out, run, identity);
  PrintSummary(run, summary, o.out);
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "Run an estimator over a scene suite, write a report");
  cmd->add_option("--suite", o->suite, "Scene suite YAML")->capture_default_str();
  cmd->add_option("--data", o->data, "Dataset folder (BOP or NOCS layout) instead of --suite");
  cmd->add_option("--format", o->format, "--data layout: auto, bop, nocs")->capture_default_str();
  cmd->add_option("--split", o->split, "--data split folder")->capture_default_str();
  cmd->add_option(
         "--estimator", o->estimator.name,
         "oracle | icp | rbp:PATH (RBP-Pose checkpoint: rbpsim's own or the official .pth) | "
         "torchscript:PATH (torch.jit.save model) | exec:COMMAND (JSON-lines child process); "
         "README \"Your own estimator\"")
      ->capture_default_str();
  cmd->add_option("--rbp-preset", o->estimator.rbp_preset,
                  "rbp: network preset of the checkpoint (paper | cpu)")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Report folder (replaced atomically)")->capture_default_str();
  cmd->add_option("--frames", o->loop.frames, "Evaluate the first N frames (0 = all)")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Override the suite's seed");
  cmd->add_option("--shard", o->shard,
                  "Evaluate shard I/N (frames k with k mod N = I-1) into a folder for merge");
  cmd->add_option_function<int>(
      "--examples", [o](int n) { o->loop.examples.fixed = o->loop.examples.worst = n; },
      "Example frames in the report: the first N frames and the N worst objects by rotation "
      "and by translation error (suites only; 0 = none; default 3)");
  cmd->add_option("--exec-timeout", o->estimator.exec_timeout_s,
                  "exec: seconds to wait for each answer")
      ->capture_default_str();
  cmd->add_option("--priors", o->estimator.priors, "Shape priors folder (icp, torchscript)")
      ->capture_default_str();
  cmd->add_flag("--gt-masks", o->loop.gt_masks,
                "Use exact visible masks instead of detector masks");
  cmd->add_option("--oracle-rot-deg", o->estimator.oracle.rotation_noise_deg,
                  "oracle: rotation noise sigma (deg)")
      ->capture_default_str();
  cmd->add_option("--oracle-trans-m", o->estimator.oracle.translation_noise_m,
                  "oracle: translation noise sigma (m)")
      ->capture_default_str();
  cmd->add_option("--oracle-size-rel", o->estimator.oracle.size_noise_rel,
                  "oracle: log-size noise sigma")
      ->capture_default_str();
  cmd->add_option("--oracle-fail", o->estimator.oracle.failure_rate,
                  "oracle: simulated failure rate")
      ->capture_default_str();
  cmd->add_option("--oracle-seed", o->estimator.oracle.seed, "oracle: noise seed")
      ->capture_default_str();
  cmd->add_option("--icp-min-points", o->estimator.icp.min_points, "icp: fewest points to fit")
      ->capture_default_str();
  cmd->add_option("--icp-visibility-weight", o->estimator.icp.visibility_weight,
                  "icp: weight of the model->observed term when ranking fits (0 = residual only)")
      ->capture_default_str();
  cmd->add_option("--icp-inliers", o->estimator.icp.inlier_fraction,
                  "icp: fraction of correspondences kept")
      ->capture_default_str();
  cmd->callback([o] { RunEval(*o); });
}

}  // namespace rbpsim::app
