#include "app/progress.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>

namespace rbpsim::app {

Progress::Progress(std::string command, std::string unit)
    : command_(std::move(command)),
      unit_(std::move(unit)),
      tty_(::isatty(::fileno(stderr))),
      start_(Clock::now()),
      last_(start_) {}

void Progress::Update(int done, int total, int skipped) {
  const auto now = Clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const int timed = done - skipped;
  const double rate = elapsed > 0 ? timed / elapsed : 0.0;
  const double eta = rate > 0 ? (total - done) / rate : 0.0;
  if (tty_) {
    if (std::chrono::duration<double>(now - last_).count() < 0.1 && done != total) return;
    const int width = 30, fill = total ? width * done / total : width;
    std::fprintf(stderr, "\r[%s%s] %d/%d %s  %.1f %s/s  ETA %.0fs ", std::string(fill, '=').c_str(),
                 std::string(width - fill, ' ').c_str(), done, total, unit_.c_str(), rate,
                 unit_.c_str(), eta);
    if (done == total) std::fprintf(stderr, "\n");
  } else {
    const bool step = total >= 10 && done % (total / 10) == 0;
    if (!step && done != total && std::chrono::duration<double>(now - last_).count() < 10) return;
    if (skipped > 0)
      spdlog::info("{}: {}/{} {} ({} skipped), {:.1f} {}/s, ETA {:.0f} s", command_, done, total,
                   unit_, skipped, rate, unit_, eta);
    else
      spdlog::info("{}: {}/{} {}, {:.1f} {}/s, ETA {:.0f} s", command_, done, total, unit_, rate,
                   unit_, eta);
  }
  last_ = now;
}

}  // namespace rbpsim::app
