// `rbpsim train` as a requeued cluster job runs it: the same command line
// again after SIGTERM (Slurm's --signal / scontrol requeue) picks up the
// checkpoint the trainer wrote on the signal, and the finished run is
// bit-identical to an uninterrupted one (model.ckpt bytes, every loss in log.csv).

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/fs.h"
#include "testing/run_rbpsim.h"
#include "testing/temp_dir.h"
#include "testing/train_log_text.h"

namespace rbpsim {
namespace {

using ::rbpsim::testing::RunRbpsim;
using ::rbpsim::testing::RunResult;

const fs::path& Dir() { return ::rbpsim::testing::ScratchDir("rbpsim_train_requeue_test"); }

constexpr int kIters = 8;

std::string TrainArgs(const fs::path& out) {
  return "--threads 2 train --suite scenes/train.yaml --preset cpu --stage 1 --iters " +
         std::to_string(kIters) +
         " --batch 4 --val-size 2 --val-every 4 --checkpoint-every 100 --warmup 2 --seed 3 "
         "--no-prefetch --out " +
         out.string();
}

// log.csv without its timing columns, header included (train_log_text.h).
std::vector<std::string> LossColumns(const fs::path& csv) {
  return ::rbpsim::testing::LogWithoutTimings(ReadFile(csv));
}

TEST(TrainRequeue, SameCommandAfterSigtermResumesBitExactly) {
  const fs::path straight = Dir() / "straight", requeued = Dir() / "requeued";
  const RunResult a = RunRbpsim(TrainArgs(straight));
  ASSERT_EQ(a.exit_code, 0) << a.output;

  // First attempt: SIGTERM once step 3 is logged (as slurmd sends it on requeue).
  const std::string script = "(" + std::string(RBPSIM_BINARY) + " " + TrainArgs(requeued) + " > " +
                             (Dir() / "first.log").string() + " 2>&1 & pid=$!; " +
                             "for i in $(seq 1 1200); do grep -q '^3,' " +
                             (requeued / "log.csv").string() +
                             " 2>/dev/null && break; sleep 0.1; done; kill -TERM $pid; wait $pid)";
  ASSERT_EQ(std::system(script.c_str()), 0) << ReadFile(Dir() / "first.log");
  const std::string first = ReadFile(Dir() / "first.log");
  ASSERT_NE(first.find("interrupted after"), std::string::npos) << first;
  ASSERT_TRUE(fs::exists(requeued / "checkpoint.pt"));
  ASSERT_LT(LossColumns(requeued / "log.csv").size(), static_cast<size_t>(kIters) + 1);

  // The requeued job: the same command line, no --resume.
  const RunResult b = RunRbpsim(TrainArgs(requeued));
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_NE(b.output.find("resuming"), std::string::npos) << b.output;
  EXPECT_EQ(LossColumns(requeued / "log.csv"), LossColumns(straight / "log.csv"));
  EXPECT_TRUE(ReadFile(requeued / "model.ckpt") == ReadFile(straight / "model.ckpt"))
      << "requeued weights differ from the uninterrupted run";

  // Requeued once more after it finished: nothing left to train, files unchanged.
  const RunResult c = RunRbpsim(TrainArgs(requeued));
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_TRUE(ReadFile(requeued / "model.ckpt") == ReadFile(straight / "model.ckpt"));
  EXPECT_EQ(LossColumns(requeued / "log.csv").size(), static_cast<size_t>(kIters) + 1);
}

TEST(TrainRequeue, RunKilledBeforeItsFirstCheckpointStartsAgain) {
  const fs::path straight = Dir() / "straight2", killed = Dir() / "killed";
  ASSERT_EQ(RunRbpsim(TrainArgs(straight)).exit_code, 0);
  // What SIGKILL before the first checkpoint leaves: options and a partial log.
  fs::create_directories(killed);
  fs::copy_file(straight / "options.json", killed / "options.json");
  WriteFileAtomic(killed / "log.csv", ReadFile(straight / "log.csv").substr(0, 200));
  const RunResult r = RunRbpsim(TrainArgs(killed));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("killed before its first checkpoint"), std::string::npos) << r.output;
  EXPECT_EQ(LossColumns(killed / "log.csv"), LossColumns(straight / "log.csv"));
  EXPECT_TRUE(ReadFile(killed / "model.ckpt") == ReadFile(straight / "model.ckpt"));
}

}  // namespace
}  // namespace rbpsim
