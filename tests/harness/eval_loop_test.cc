// The evaluation loop in-process: frames run in parallel, and the records must
// not depend on the thread count (eval_loop.h promises it; the accuracy gate's
// baseline depends on it). The ThreadSanitizer build runs this test for the
// frame loop's data races (issue 16; scripts/tsan_tests.sh).

#include "harness/eval_loop.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/fs.h"
#include "dataset/render_job.h"
#include "harness/estimators.h"
#include "report/records_io.h"
#include "testing/temp_dir.h"

namespace rbpsim::harness {
namespace {

constexpr int kFrames = 6;

scene::Suite CiSuite() {
  return scene::LoadSuite((fs::path(RBPSIM_SOURCE_DIR) / "scenes/ci.yaml").string());
}

// The records as JSON lines, without the wall-clock latency.
std::vector<std::string> Lines(const EvalRun& run) {
  std::vector<std::string> lines;
  for (const eval::Record& r : run.records) {
    auto j = report::RecordToJson(r);
    j.erase("latency_ms");
    lines.push_back(j.dump());
  }
  return lines;
}

std::unique_ptr<PoseEstimator> Icp() {
  EstimatorOptions options;
  options.name = "icp";
  options.priors = (fs::path(RBPSIM_SOURCE_DIR) / "assets/priors").string();
  return MakeEstimator(options);
}

TEST(EvalLoop, SuiteRecordsDoNotDependOnTheThreadCount) {
  const scene::Suite suite = CiSuite();
  std::vector<std::vector<std::string>> runs;
  for (int threads : {1, 2, 3}) {
    LoopOptions options;
    options.frames = kFrames;
    options.threads = threads;
    int calls = 0, last_done = 0;
    options.progress = [&](int done, int total) {
      ++calls;
      EXPECT_EQ(done, last_done + 1);  // serialized and counting up
      EXPECT_EQ(total, kFrames);
      last_done = done;
    };
    auto estimator = Icp();
    const EvalRun run = EvaluateSuite(suite, *estimator, options);
    EXPECT_EQ(calls, kFrames);
    EXPECT_EQ(run.info.num_frames, kFrames);
    ASSERT_FALSE(run.records.empty());
    for (size_t k = 1; k < run.records.size(); ++k)
      EXPECT_LE(run.records[k - 1].frame, run.records[k].frame) << "records in frame order";
    runs.push_back(Lines(run));
  }
  EXPECT_EQ(runs[0], runs[1]);
  EXPECT_EQ(runs[0], runs[2]);
}

TEST(EvalLoop, DatasetRecordsDoNotDependOnTheThreadCount) {
  const fs::path dir = testing::FreshTempDir("eval_loop_dataset");
  dataset::RenderJobOptions render;
  render.out = dir / "render";
  render.max_frames = kFrames;
  render.bop_models = false;
  dataset::RunRenderJob(CiSuite(), render);
  const DatasetLayout layout = DetectDataLayout((dir / "render").string(), "auto", "test");
  std::vector<std::vector<std::string>> runs;
  for (int threads : {1, 2}) {
    LoopOptions options;
    options.threads = threads;
    auto estimator = Icp();
    const EvalRun run = EvaluateDataset(layout, *estimator, options);
    EXPECT_EQ(run.info.num_frames, kFrames);
    ASSERT_FALSE(run.records.empty());
    runs.push_back(Lines(run));
  }
  EXPECT_EQ(runs[0], runs[1]);
}

}  // namespace
}  // namespace rbpsim::harness
