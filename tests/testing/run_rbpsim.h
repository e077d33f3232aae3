#pragma once
// Runs the rbpsim binary as a user would, for the end-to-end CLI tests. The
// test target defines RBPSIM_BINARY (the binary's path, see rbpsim_add_cli_test).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace rbpsim::testing {

struct RunResult {
  int exit_code;       ///< the process's exit status, -1 if it did not exit normally (a crash)
  std::string output;  ///< stdout and stderr together
};

/// Runs a shell command line and collects its output (stdout and stderr).
inline RunResult RunCommand(const std::string& command_line) {
  const std::string command = command_line + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  EXPECT_NE(pipe, nullptr) << command;
  if (pipe == nullptr) return {-1, ""};
  std::string output;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

/// Runs `rbpsim <args>` through the shell and collects its output.
inline RunResult RunRbpsim(const std::string& args) {
  return RunCommand(std::string(RBPSIM_BINARY) + " " + args);
}

}  // namespace rbpsim::testing
