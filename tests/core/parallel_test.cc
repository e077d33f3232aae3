// ParallelFor runs every iteration even when the enclosing task group is
// cancelled, and still passes its own iterations' exceptions on.

#include "core/parallel.h"

#include <gtest/gtest.h>
#include <tbb/blocked_range.h>

#include <atomic>
#include <stdexcept>

namespace rbpsim {
namespace {

constexpr int kCount = 10000;

TEST(ParallelFor, RunsEveryIterationInsideACancelledGroup) {
  std::atomic<int> plain{0}, by_index{0}, by_range{0};
  tbb::task_group_context outer;
  tbb::parallel_for(
      0, 1,
      [&](int) {
        outer.cancel_group_execution();
        // What ParallelFor guards against: a nested loop in the cancelled
        // group runs only some of its iterations (here none or a few).
        tbb::parallel_for(0, kCount, [&](int) { ++plain; });
        ParallelFor(0, kCount, [&](int) { ++by_index; });
        ParallelFor(tbb::blocked_range<int>(0, kCount),
                    [&](const tbb::blocked_range<int>& r) { by_range += r.size(); });
      },
      outer);
  EXPECT_LT(plain.load(), kCount);
  EXPECT_EQ(by_index.load(), kCount);
  EXPECT_EQ(by_range.load(), kCount);
}

TEST(ParallelFor, AnIterationsExceptionComesOut) {
  std::atomic<int> ran{0};
  EXPECT_THROW(ParallelFor(0, kCount,
                           [&](int i) {
                             ++ran;
                             if (i == kCount / 2) throw std::runtime_error("iteration failed");
                           }),
               std::runtime_error);
  EXPECT_GE(ran.load(), 1);
}

}  // namespace
}  // namespace rbpsim
