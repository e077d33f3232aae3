#pragma once
// Progress with ETA on stderr for long commands (render, eval): a one-line bar
// on a terminal, plain log lines (every 10 % or 10 s) otherwise.

#include <chrono>
#include <string>

namespace rbpsim::app {

class Progress {
 public:
  /// `command` prefixes the log lines ("render"), `unit` counts ("frames").
  Progress(std::string command, std::string unit);
  /// `done` of `total` finished, `skipped` of them by an earlier run (not timed).
  /// Thread-compatible: call from one thread at a time.
  void Update(int done, int total, int skipped = 0);

 private:
  using Clock = std::chrono::steady_clock;
  std::string command_, unit_;
  bool tty_;
  Clock::time_point start_, last_;
};

}  // namespace rbpsim::app
