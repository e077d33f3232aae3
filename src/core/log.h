#pragma once
// Logging goes through spdlog. SetupLogging picks the level once, in main.

#include <spdlog/spdlog.h>

#include <memory>
#include <string>

namespace rbpsim {

/// "trace", "debug", "info", "warn", "error"; throws InputError otherwise.
void SetupLogging(const std::string& level);

/// Sets the worker thread count used by TBB-parallel code (0 = all cores).
/// Keep the returned object alive for the duration of the parallel work.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;
  int threads() const { return threads_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int threads_;
};

}  // namespace rbpsim
