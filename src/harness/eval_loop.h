#pragma once
// The evaluation loop as a library: a scene suite (frames synthesized on the
// fly) or a dataset folder (BOP or NOCS layout) → an estimator → one
// eval::Record per ground-truth object. `rbpsim eval` and `rbpsim regress`
// call it; so can coverage studies and sharded runs.
//
// Every ground-truth object of every frame becomes one record, in frame order
// and, within a frame, in ground-truth order: objects the detector missed or
// that kept no observed point fail with "not detected (no mask or no valid
// depth)", so they lower recall exactly as a missed detection does in the
// official AP. Frames run in parallel on `threads` workers; the estimator is
// called under a lock (estimators need not be thread-safe), so the records do
// not depend on the thread count.
//
//   harness::EstimatorOptions eo; eo.name = "icp";
//   auto estimator = harness::MakeEstimator(eo);
//   harness::EvalRun run = harness::EvaluateSuite(scene::LoadSuite("scenes/ci.yaml"),
//                                                 *estimator, {});
//   harness::WriteEvalFolder("reports/ci", run);

#include <functional>
#include <string>
#include <vector>

#include "core/fs.h"
#include "core/object_sample.h"
#include "core/shard.h"
#include "eval/record.h"
#include "harness/example_frames.h"
#include "report/metrics_json.h"
#include "scene/suite.h"

namespace rbpsim::harness {

/// Records of one run and what metrics.json says about it ("run": suite, seed,
/// estimator, frames, timing; the commit is filled in by WriteEvalFolder).
struct EvalRun {
  std::vector<eval::Record> records;
  report::RunInfo info;                ///< info.num_frames: the frames evaluated (this shard's)
  Shard shard;                         ///< which frames of the frame set were evaluated
  int frames_total = 0;                ///< frames in the frame set (all shards)
  std::vector<ExampleFrame> examples;  ///< suite runs: the report's example frames
};

struct LoopOptions {
  int frames = 0;         ///< evaluate the first N frames (0 = all)
  bool gt_masks = false;  ///< exact visible masks instead of the detector's
  int threads = 2;        ///< frame workers (0 = all cores)
  Shard shard;            ///< evaluate only this shard's frames (eval_shard.h)
  /// Called after each frame with (frames done, frames in the run), one call at
  /// a time (for a progress bar); may be empty.
  std::function<void(int, int)> progress;
  /// Example frames of suite runs (example_frames.h); fixed = worst = 0: none.
  ExampleOptions examples;
  /// Throws InputError when frames, threads or the example counts are < 0 or the
  /// shard is invalid.
  void Check() const;
};

/// Synthesizes the suite's frames (seed as in `suite`) and evaluates them.
/// Throws InputError when the suite's meshes cannot be read.
EvalRun EvaluateSuite(const scene::Suite& suite, PoseEstimator& estimator,
                      const LoopOptions& options = {});

/// Where a dataset's split lives and in which layout.
struct DatasetLayout {
  std::string name;    ///< the --data argument, as given (used in messages)
  std::string layout;  ///< "bop" | "nocs"
  fs::path dir;        ///< folder holding <split>/
  std::string split = "test";
};

/// Finds the layout of `data`: a BOP split holds <scene>/scene_gt.json, a NOCS
/// split <folder>/<im>_meta.txt; a `rbpsim render` output root holds bop/ or
/// nocs/. `format`: auto | bop | nocs. Throws InputError naming the folder.
DatasetLayout DetectDataLayout(const std::string& data, const std::string& format,
                               const std::string& split);

/// Evaluates every image of the dataset (record suite "data:<folder name>",
/// frame = image index). Throws InputError naming the file and object when a
/// file is malformed or an object has no category or ground truth, or when the
/// binary was built without the dataset module.
EvalRun EvaluateDataset(const DatasetLayout& layout, PoseEstimator& estimator,
                        const LoopOptions& options = {});

}  // namespace rbpsim::harness
