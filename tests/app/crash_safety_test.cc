// Crash and disk-full safety of the commands that write outputs (issue 16):
// `render`, `eval` and (when built with LibTorch) `train` are killed with
// SIGKILL at seeded points and rerun or resumed; a write limit (RLIMIT_FSIZE
// in the child, with SIGXFSZ ignored so that writes fail with EFBIG, as on a
// full disk) must give a clear error and leave nothing a rerun would take for
// finished.
//
// Kill points are seeded: the killer waits until the output holds a seeded
// number of files (render), log rows (train) or a seeded fraction of the
// uninterrupted run's wall time has passed (eval, whose folder appears at once
// at the end), then sends SIGKILL.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "testing/records_text.h"
#include "testing/train_log_text.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using ::rbpsim::testing::JsonlWithoutLatency;
using ::testing::HasSubstr;

std::string Source(const std::string& p) { return std::string(RBPSIM_SOURCE_DIR) + "/" + p; }

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A running `rbpsim <args>`; stdout and stderr go to a pipe the parent drains.
struct Child {
  pid_t pid = -1;
  int out_fd = -1;
};

// `fsize_limit` > 0: the child runs under RLIMIT_FSIZE with SIGXFSZ ignored
// (both survive exec), so an oversized write fails with EFBIG.
Child Spawn(const std::vector<std::string>& args, rlim_t fsize_limit = 0) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], 1);
    dup2(fds[1], 2);
    close(fds[0]);
    close(fds[1]);
    if (fsize_limit > 0) {
      signal(SIGXFSZ, SIG_IGN);
      const rlimit limit{fsize_limit, fsize_limit};
      setrlimit(RLIMIT_FSIZE, &limit);
    }
    std::vector<char*> argv;
    std::string binary = RBPSIM_BINARY;
    argv.push_back(binary.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(fds[1]);
  fcntl(fds[0], F_SETFL, O_NONBLOCK);
  return {pid, fds[0]};
}

struct Outcome {
  bool killed = false;  ///< ended by our SIGKILL (not finished before it)
  int exit_code = -1;   ///< when it exited normally
  std::string output;
};

void Drain(Child& c, std::string* output) {
  char buffer[4096];
  ssize_t n;
  while ((n = read(c.out_fd, buffer, sizeof buffer)) > 0) output->append(buffer, n);
}

// Waits for the child, killing it first as soon as `kill_now()` says so.
template <typename KillNow>
Outcome WaitOrKill(Child c, KillNow kill_now) {
  Outcome o;
  int status = 0;
  bool sent = false;
  for (;;) {
    Drain(c, &o.output);
    const pid_t r = waitpid(c.pid, &status, WNOHANG);
    if (r == c.pid) break;
    if (!sent && kill_now()) {
      kill(c.pid, SIGKILL);
      sent = true;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  fcntl(c.out_fd, F_SETFL, 0);
  Drain(c, &o.output);
  close(c.out_fd);
  o.killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

Outcome RunToEnd(const std::vector<std::string>& args, rlim_t fsize_limit = 0) {
  return WaitOrKill(Spawn(args, fsize_limit), [] { return false; });
}

// Relative path -> bytes of every regular file under `root`.
std::map<std::string, std::string> Tree(const fs::path& root) {
  std::map<std::string, std::string> files;
  if (!fs::exists(root)) return files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = ReadAll(e.path());
  return files;
}

size_t CountFiles(const fs::path& root) {
  std::error_code ec;
  size_t n = 0;
  for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::end(it);
       it.increment(ec))
    n += it->is_regular_file(ec);
  return n;
}

bool IsTemporary(const std::string& name) { return name.find(".tmp-") != std::string::npos; }

// The render manifest records when and where each shard finished
// (`shards_done`: seconds, UTC time, host), which no two runs share; every
// other byte of it must match.
bool SameFile(const std::string& name, const std::string& a, const std::string& b) {
  if (a == b) return true;
  if (fs::path(name).filename() != "rbpsim_render.json") return false;
  auto ja = nlohmann::json::parse(a, nullptr, false), jb = nlohmann::json::parse(b, nullptr, false);
  if (ja.is_discarded() || jb.is_discarded() || !ja.is_object() || !jb.is_object()) return false;
  ja.erase("shards_done");
  jb.erase("shards_done");
  return ja == jb;
}

// Names of files that differ, are missing or extra in `got` against `want`. A
// process killed inside WriteFileAtomic leaves its "<file>.tmp-<pid>" behind:
// never read (readers and resume look at final names only), so not a
// difference; `temporaries` counts them.
std::vector<std::string> Differences(const std::map<std::string, std::string>& want,
                                     const std::map<std::string, std::string>& got,
                                     int* temporaries = nullptr) {
  std::vector<std::string> diff;
  for (const auto& [name, bytes] : want) {
    auto it = got.find(name);
    if (it == got.end())
      diff.push_back("missing " + name);
    else if (!SameFile(name, bytes, it->second))
      diff.push_back("differs " + name);
  }
  for (const auto& [name, bytes] : got) {
    if (want.count(name)) continue;
    if (IsTemporary(name) && temporaries)
      ++*temporaries;
    else
      diff.push_back("extra " + name);
  }
  return diff;
}

class CrashSafety : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rbpsim_crash_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

const std::string kSuite = "tests/app/data/crash_tiny.yaml";

std::vector<std::string> RenderArgs(const fs::path& out) {
  return {"--threads", "2",          "render",   "--scene",     Source(kSuite),
          "--out",     out.string(), "--format", "bop,nocs,exr"};
}

TEST_F(CrashSafety, RenderKilledAtSeededPointsResumesByteIdentical) {
  const Outcome ref = RunToEnd(RenderArgs(dir_ / "ref"));
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  const auto want = Tree(dir_ / "ref");
  ASSERT_GT(want.size(), 20u);
  int killed = 0;
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    std::mt19937 rng(seed);
    const size_t at = 1 + rng() % (want.size() - 1);  // files present when killed
    const fs::path out = dir_ / ("kill" + std::to_string(seed));
    const Outcome k = WaitOrKill(Spawn(RenderArgs(out)), [&] { return CountFiles(out) >= at; });
    killed += k.killed;
    const size_t left = CountFiles(out);
    const Outcome rerun = RunToEnd(RenderArgs(out));
    ASSERT_EQ(rerun.exit_code, 0) << "seed " << seed << ": " << rerun.output;
    int temporaries = 0;
    EXPECT_THAT(Differences(want, Tree(out), &temporaries), ::testing::IsEmpty())
        << "seed " << seed << ": killed with " << left << " files (target " << at << ")";
    std::printf("render kill seed %u: at >= %zu files (had %zu), killed %d, stale temporaries %d\n",
                seed, at, left, k.killed ? 1 : 0, temporaries);
  }
  // The kills must land mid-run, or this tests nothing.
  EXPECT_GE(killed, 4);
}

std::vector<std::string> EvalArgs(const fs::path& out) {
  return {"--threads",   "2",      "eval",  "--suite",   Source(kSuite),
          "--estimator", "oracle", "--out", out.string()};
}

TEST_F(CrashSafety, EvalKilledAtSeededPointsLeavesNoFolderOrAWholeOne) {
  const auto t0 = Clock::now();
  const Outcome ref = RunToEnd(EvalArgs(dir_ / "ref"));
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  // Every byte but each object's measured latency_ms must match.
  const std::string records = JsonlWithoutLatency(ReadAll(dir_ / "ref" / "records.jsonl"));
  ASSERT_FALSE(records.empty());
  int killed = 0;
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    std::mt19937 rng(seed);
    const double fraction = 0.2 + 0.8 * std::uniform_real_distribution<double>(0, 1)(rng);
    const fs::path out = dir_ / ("kill" + std::to_string(seed));
    const auto start = Clock::now();
    const Outcome k = WaitOrKill(Spawn(EvalArgs(out)), [&] {
      return std::chrono::duration<double>(Clock::now() - start).count() >= fraction * seconds;
    });
    killed += k.killed;
    if (fs::exists(out)) {  // then whole: every file, the same records
      for (const char* f : {"records.jsonl", "records.csv", "metrics.json", "index.html"})
        EXPECT_TRUE(fs::is_regular_file(out / f)) << "seed " << seed << ": " << f;
      EXPECT_EQ(JsonlWithoutLatency(ReadAll(out / "records.jsonl")), records) << "seed " << seed;
    }
    std::printf("eval kill seed %u: at %.2f of %.1f s, killed %d, folder %s\n", seed, fraction,
                seconds, k.killed ? 1 : 0, fs::exists(out) ? "whole" : "absent");
    const Outcome rerun = RunToEnd(EvalArgs(out));
    ASSERT_EQ(rerun.exit_code, 0) << "seed " << seed << ": " << rerun.output;
    EXPECT_EQ(JsonlWithoutLatency(ReadAll(out / "records.jsonl")), records) << "seed " << seed;
  }
  EXPECT_GE(killed, 3);
}

// A file-size limit below the largest output file: exit 2 naming the file and
// EFBIG's reason, then a rerun without the limit gives the uninterrupted bytes
// (so no truncated file was left in place of a finished one).
TEST_F(CrashSafety, RenderUnderAWriteLimitFailsCleanlyAndRerunIsWhole) {
  const Outcome ref = RunToEnd(RenderArgs(dir_ / "ref"));
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  const auto want = Tree(dir_ / "ref");
  size_t largest = 0;
  for (const auto& [name, bytes] : want) largest = std::max(largest, bytes.size());
  const fs::path out = dir_ / "limited";
  const Outcome limited = RunToEnd(RenderArgs(out), static_cast<rlim_t>(largest / 2));
  EXPECT_EQ(limited.exit_code, 2) << limited.output;
  EXPECT_THAT(limited.output, HasSubstr("File too large")) << limited.output;
  for (const auto& [name, bytes] : Tree(out)) {
    EXPECT_LE(bytes.size(), largest / 2) << name;
    EXPECT_THAT(name, ::testing::Not(HasSubstr(".tmp-"))) << "temporary file left behind";
  }
  const Outcome rerun = RunToEnd(RenderArgs(out));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_THAT(Differences(want, Tree(out)), ::testing::IsEmpty());
}

TEST_F(CrashSafety, EvalUnderAWriteLimitFailsCleanlyWithoutAFolder) {
  const fs::path out = dir_ / "limited";
  const Outcome limited = RunToEnd(EvalArgs(out), 2048);
  EXPECT_EQ(limited.exit_code, 2) << limited.output;
  EXPECT_THAT(limited.output, HasSubstr("File too large")) << limited.output;
  EXPECT_FALSE(fs::exists(out));
  // Nor a staging folder beside it.
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_THAT(e.path().filename().string(), ::testing::Not(HasSubstr("staging")));
}

#ifdef RBPSIM_TEST_TRAIN
std::vector<std::string> TrainArgs(const fs::path& out, bool resume) {
  std::vector<std::string> a = {"--threads",
                                "2",
                                "train",
                                "--suite",
                                Source(kSuite),
                                "--preset",
                                "cpu",
                                "--stage",
                                "1",
                                "--iters",
                                "6",
                                "--batch",
                                "2",
                                "--checkpoint-every",
                                "2",
                                "--val-every",
                                "3",
                                "--val-size",
                                "2",
                                "--warmup",
                                "0",
                                "--out",
                                out.string()};
  if (resume) a.push_back("--resume");
  return a;
}

size_t LogRows(const fs::path& csv) {
  const std::string text = ReadAll(csv);
  const size_t lines = static_cast<size_t>(std::count(text.begin(), text.end(), '\n'));
  return lines > 0 ? lines - 1 : 0;
}

// log.csv without its timing columns (train_log_text.h).
std::vector<std::string> LogWithoutTimes(const fs::path& csv) {
  return ::rbpsim::testing::LogWithoutTimings(ReadAll(csv));
}

TEST_F(CrashSafety, TrainKilledAtSeededPointsResumesBitExactly) {
  const Outcome ref = RunToEnd(TrainArgs(dir_ / "ref", false));
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  int killed = 0;
  for (unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    const size_t rows = 2 + rng() % 4;  // log rows (steps) written when killed: 2-5 of 6
    const fs::path out = dir_ / ("kill" + std::to_string(seed));
    const Outcome k =
        WaitOrKill(Spawn(TrainArgs(out, false)), [&] { return LogRows(out / "log.csv") >= rows; });
    killed += k.killed;
    // Killed before the first checkpoint: nothing to resume (train refuses to
    // start over in a folder holding a run), so the folder is started afresh.
    const bool has_checkpoint = fs::exists(out / "checkpoint.pt");
    std::printf("train kill seed %u: at >= %zu log rows, killed %d, checkpoint %d\n", seed, rows,
                k.killed ? 1 : 0, has_checkpoint ? 1 : 0);
    if (!has_checkpoint) fs::remove_all(out);
    const Outcome rerun = RunToEnd(TrainArgs(out, has_checkpoint));
    ASSERT_EQ(rerun.exit_code, 0) << "seed " << seed << ": " << rerun.output;
    for (const char* f : {"checkpoint.pt", "model.ckpt", "options.json"})
      EXPECT_TRUE(ReadAll(out / f) == ReadAll(dir_ / "ref" / f)) << "seed " << seed << ": " << f;
    EXPECT_EQ(LogWithoutTimes(out / "log.csv"), LogWithoutTimes(dir_ / "ref" / "log.csv"))
        << "seed " << seed;
  }
  EXPECT_GE(killed, 2);
}
#endif

}  // namespace
