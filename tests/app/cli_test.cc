// End-to-end checks of the CLI contract: bad input exits 2 with a message,
// never a crash; help exits 0.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "testing/run_rbpsim.h"

namespace {

using ::rbpsim::testing::RunCommand;
using ::rbpsim::testing::RunRbpsim;
using ::rbpsim::testing::RunResult;

TEST(Cli, InfoReportsThreadsAndBlas) {
  const RunResult r = RunRbpsim("--threads 1 info");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("threads: 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("blas:"), std::string::npos) << r.output;
}

TEST(Cli, HelpExitsZero) { EXPECT_EQ(RunRbpsim("--help").exit_code, 0); }

TEST(Cli, MissingOrUnknownSubcommandExitsTwo) {
  EXPECT_EQ(RunRbpsim("").exit_code, 2);
  EXPECT_EQ(RunRbpsim("no-such-command").exit_code, 2);
}

TEST(Cli, BadGlobalOptionsExitTwoWithAMessage) {
  RunResult r = RunRbpsim("--threads -3 info");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--threads must be >= 0"), std::string::npos) << r.output;
  r = RunRbpsim("--threads abc info");
  EXPECT_EQ(r.exit_code, 2);
  r = RunRbpsim("--log-level loud info");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown level"), std::string::npos) << r.output;
}

// rbpsim starts without LibTorch and hands what needs it to rbpsim-torch
// (src/app/CMakeLists.txt). The dynamic loader lists the libraries a start
// maps (LD_TRACE_LOADED_OBJECTS, what ldd does) without running the binary.
TEST(Cli, StartsWithoutLibTorch) {
  const RunResult r = RunCommand(std::string("LD_TRACE_LOADED_OBJECTS=1 ") + RBPSIM_BINARY);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("libembree3"), std::string::npos) << r.output;  // it did list them
  EXPECT_EQ(r.output.find("libtorch"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("libc10"), std::string::npos) << r.output;
}

#if RBPSIM_BINARY_HAS_TORCH
TEST(Cli, LibTorchCommandsRunAsRbpsimTorch) {
  // Listed with their summaries, and their own options (help included) are rbpsim-torch's.
  RunResult r = RunRbpsim("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("train "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("pose-net "), std::string::npos) << r.output;
  r = RunRbpsim("train --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("--suite"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--reference-gcn"), std::string::npos) << r.output;
  r = RunRbpsim("--threads 1 pose-net --points nowhere.txt");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--weights is required"), std::string::npos) << r.output;
  // The bench's LibTorch sections, and info's BLAS line, are LibTorch's process.
  r = RunRbpsim("bench --list");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("pose "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("renderer "), std::string::npos) << r.output;
  r = RunRbpsim("bench --only nope");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("renderer, shapes, synthesis, train, pose"), std::string::npos)
      << r.output;
}

TEST(Cli, WithoutRbpsimTorchBesideItSaysSo) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "cli_test_alone";
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(RBPSIM_BINARY, dir / "rbpsim");
  for (const char* args : {" train --suite scenes/train.yaml --out x", " info",
                           " eval --suite scenes/ci.yaml --estimator rbp:m.ckpt --out x"}) {
    const RunResult r = RunCommand((dir / "rbpsim").string() + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find("needs LibTorch"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find((dir / "rbpsim-torch").string()), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "x"));
  fs::remove_all(dir);
}
#endif

}  // namespace
