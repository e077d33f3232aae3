#include "eval/average_precision.h"

#include <gtest/gtest.h>

namespace rbpsim::eval {
namespace {

TEST(AveragePrecision, HandWorkedList) {
  // Sorted by score: TP FP TP TP FP, 4 ground truths.
  // precision 1, 1/2, 2/3, 3/4, 3/5; recall 1/4, 1/4, 1/2, 3/4, 3/4.
  // Envelope at the recall steps: 1 (k=1), 3/4 (k=3), 3/4 (k=4).
  // AP = 1/4 * 1 + 1/4 * 3/4 + 1/4 * 3/4 = 0.625 (recall never reaches 1).
  EXPECT_NEAR(VocAveragePrecision({1, 0, 1, 1, 0}, 4), 0.625, 1e-7);
}

TEST(AveragePrecision, PerfectAndEmpty) {
  EXPECT_NEAR(VocAveragePrecision({1, 1, 1}, 3), 1.0, 1e-12);
  EXPECT_EQ(VocAveragePrecision({}, 3), 0.0);
  EXPECT_EQ(VocAveragePrecision({0, 0}, 3), 0.0);
  EXPECT_EQ(VocAveragePrecision({}, 0), 0.0);
  // A late false positive does not lower AP; an early one halves it here.
  EXPECT_NEAR(VocAveragePrecision({1, 1, 0}, 2), 1.0, 1e-12);
  EXPECT_NEAR(VocAveragePrecision({0, 1}, 1), 0.5, 1e-12);
}

}  // namespace
}  // namespace rbpsim::eval
