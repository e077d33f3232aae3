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

// The resampling path (one bit of a flags byte, only the recall steps) gives
// the same double, bit for bit, as the official-order computation.
TEST(AveragePrecision, OfBitEqualsTheFullComputation) {
  ApScratch scratch;
  uint64_t state = 99;
  for (int trial = 0; trial < 500; ++trial) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const size_t n = (state >> 33) % 60;
    std::vector<uint8_t> flags(n);
    for (uint8_t& f : flags) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      f = static_cast<uint8_t>(state >> 56);
    }
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<uint8_t> matched(n);
      int64_t tp = 0;
      for (size_t k = 0; k < n; ++k) tp += matched[k] = (flags[k] >> bit) & 1;
      for (int64_t num_gt : {tp, tp + 1, tp + 7, int64_t{0}}) {
        if (num_gt == 0 && tp > 0) continue;
        EXPECT_EQ(VocAveragePrecisionOfBit(flags.data(), n, bit, num_gt, scratch),
                  VocAveragePrecision(matched, num_gt))
            << trial << " " << bit << " " << num_gt;
      }
    }
  }
}

}  // namespace
}  // namespace rbpsim::eval
