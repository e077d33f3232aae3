// Shard I/N: parsing, and the frames of N shards partition the frame set.

#include "core/shard.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace rbpsim {
namespace {

TEST(Shard, ParsesOneBasedAndPrintsItBack) {
  const Shard s = ParseShard("2/5");
  EXPECT_EQ(s.index, 1);
  EXPECT_EQ(s.count, 5);
  EXPECT_EQ(s.ToString(), "2/5");
  EXPECT_EQ(ParseShard("1/1").ToString(), "1/1");
}

TEST(Shard, RejectsMalformedText) {
  for (const char* bad : {"", "0/3", "4/3", "1/0", "-1/3", "a/b", "1/3x", "2", "1:3"})
    EXPECT_THROW(ParseShard(bad), InputError) << bad;
  EXPECT_THROW((Shard{3, 3}.Check()), InputError);
}

TEST(Shard, ShardsPartitionTheFrames) {
  for (int total : {0, 1, 7, 48}) {
    for (int n : {1, 2, 3, 5, 64}) {
      std::vector<int> owner(total, -1);
      for (int i = 0; i < n; ++i) {
        const Shard s{i, n};
        int last = -1;
        for (int k : s.Frames(total)) {
          EXPECT_GT(k, last);
          EXPECT_TRUE(s.Owns(k));
          EXPECT_EQ(owner[k], -1) << "frame " << k << " in two shards";
          owner[k] = i;
          last = k;
        }
      }
      for (int k = 0; k < total; ++k) EXPECT_EQ(owner[k], k % n) << total << " " << n;
    }
  }
}

}  // namespace
}  // namespace rbpsim
