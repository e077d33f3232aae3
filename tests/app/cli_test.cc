// End-to-end checks of the CLI contract: bad input exits 2 with a message,
// never a crash; help exits 0.

#include <gtest/gtest.h>

#include <string>

#include "testing/run_rbpsim.h"

namespace {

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

}  // namespace
