#pragma once
// CPU clocks for benchmarks: what work costs in core-ms even when other
// processes load the machine and stretch the wall time.

#include <ctime>

namespace rbpsim {

/// CPU time of the whole process (all threads), milliseconds.
inline double ProcessCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

}  // namespace rbpsim
