#include "core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "core/error.h"

namespace rbpsim {

void SetupLogging(const std::string& level) {
  const auto parsed = spdlog::level::from_str(level);
  if (parsed == spdlog::level::off && level != "off") {
    ThrowInputError("--log-level: unknown level \"{}\" (trace, debug, info, warn, error, off)",
                    level);
  }
  // Logs go to stderr so that JSON printed on stdout stays machine-readable.
  auto logger = spdlog::stderr_color_mt("rbpsim");
  logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  spdlog::set_default_logger(logger);
  spdlog::set_level(parsed);
}

struct ThreadLimit::Impl {
  tbb::global_control control;
  explicit Impl(int n) : control(tbb::global_control::max_allowed_parallelism, n) {}
};

ThreadLimit::ThreadLimit(int threads) {
  if (threads < 0) ThrowInputError("--threads must be >= 0 (0 = all cores), got {}", threads);
  threads_ = threads == 0 ? tbb::info::default_concurrency() : threads;
  impl_ = std::make_unique<Impl>(threads_);
}

ThreadLimit::~ThreadLimit() = default;

}  // namespace rbpsim
