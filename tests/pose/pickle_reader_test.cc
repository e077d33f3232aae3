// The state_dict pickle reader on well-formed and hostile pickles: every
// malformed input is an InputError naming the file, never a hang or a crash.

#include "pose/pickle_reader.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "core/error.h"
#include "pickle_bytes.h"

namespace rbpsim::pose {
namespace {

using testing::PickleBytes;
using namespace std::string_literals;

void ExpectInputError(const std::string& bytes, const std::string& what) {
  try {
    ParseStateDictPickle(bytes, "hostile.pth");
    FAIL() << "parsed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hostile.pth"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

// LibTorch's unpickler sizes its memo table by the largest key: a LONG_BINPUT
// of 2^27 in a 25 kB official checkpoint made it allocate 4.3 GB.
TEST(PickleReader, MemoKeysBeyondTheValuesReadAreRefused) {
  // PROTO 2, EMPTY_DICT, BINPUT 0, STOP: fine.
  EXPECT_TRUE(ParseStateDictPickle(std::string("\x80\x02}q\x00.", 6), "x.pth").empty());
  PickleBytes p;
  p.Proto().EmptyDict().Put(0x08000322).Stop();
  ExpectInputError(p.bytes, "memo key 134218530 exceeds the 1 values read so far");
}

TEST(PickleReader, TruncatedPickleIsAnInputError) {
  // PROTO 2, EMPTY_DICT, then the stream ends without STOP.
  EXPECT_THROW(ParseStateDictPickle(std::string("\x80\x02}", 3), "x.pth"), InputError);
  // PROTO 2, EMPTY_DICT, STOP: a valid empty dict.
  EXPECT_TRUE(ParseStateDictPickle(std::string("\x80\x02}.", 4), "x.pth").empty());
}

TEST(PickleReader, ReadsNestedTensorRecords) {
  PickleBytes p;
  p.Proto().EmptyDict().Str("state_dict").EmptyDict();
  p.Str("a.weight").Tensor("0", /*offset=*/2, {3, 4}, {4, 1}).SetItem();
  p.SetItem().Stop();
  const auto entries = ParseStateDictPickle(p.bytes, "x.pth");
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].first, "state_dict.a.weight");
  EXPECT_EQ(entries[0].second.storage_key, "0");
  EXPECT_EQ(entries[0].second.storage_type, "FloatStorage");
  EXPECT_EQ(entries[0].second.storage_offset, 2);
  EXPECT_EQ(entries[0].second.shape, (std::vector<int64_t>{3, 4}));
  EXPECT_EQ(entries[0].second.stride, (std::vector<int64_t>{4, 1}));
}

TEST(PickleReader, SelfReferencingDictIsAnError) {
  // d = {}; d["a"] = d: PROTO 2, EMPTY_DICT, BINPUT 0, BINUNICODE "a", BINGET 0,
  // SETITEM, STOP (15 bytes). Flatten used to recurse on it without end.
  const std::string d("\x80\x02}q\x00X\x01\x00\x00\x00\x61h\x00s.", 15);
  ExpectInputError(d, "reached twice");
  // Two dicts holding each other.
  PickleBytes p;
  p.Proto().EmptyDict().Put(0).Str("x").EmptyDict().Put(1).Str("y").Get(0).SetItem().SetItem();
  p.Stop();
  ExpectInputError(p.bytes, "reached twice");
}

TEST(PickleReader, SharedDictsCannotMultiplyTheOutput) {
  // d0 = {"t": tensor}; d_k = {"a": d_{k-1}, "b": d_{k-1}}: 2^k names from k levels
  // (12 here, within the depth limit; 40 levels of 17 bytes would give 2^40).
  PickleBytes p;
  p.Proto().EmptyDict().Str("t").Tensor("0", 0, {1}, {1}).SetItem().Put(0);
  for (int k = 1; k <= 12; ++k) {
    p.EmptyDict().Str("a").Get(k - 1).SetItem().Str("b").Get(k - 1).SetItem().Put(k);
  }
  p.Stop();
  ExpectInputError(p.bytes, "reached twice");
}

TEST(PickleReader, DeepNestingIsAnError) {
  // 10,000 dicts, each the only value of the one before.
  PickleBytes p;
  p.Proto();
  for (int k = 0; k < 10000; ++k) p.EmptyDict().Str("k");
  p.EmptyDict();
  for (int k = 0; k < 10000; ++k) p.SetItem();
  p.Stop();
  ExpectInputError(p.bytes, "nested deeper");
  // 200,000 1-tuples nested in each other, then dropped: freed without recursion.
  PickleBytes t;
  t.Proto().EmptyDict().Str("x").bytes += ")" + std::string(200000, '\x85');
  t.SetItem().Stop();
  EXPECT_TRUE(ParseStateDictPickle(t.bytes, "x.pth").empty());
}

TEST(PickleReader, BadTensorRecordsAreErrors) {
  // Fewer strides than sizes: checkpoint.cc indexed the stride list by the size list.
  PickleBytes p;
  p.Proto().EmptyDict().Str("w").Tensor("0", 0, {3, 4}, {4}).SetItem().Stop();
  ExpectInputError(p.bytes, "2 sizes but 1 strides");
  PickleBytes q;
  q.Proto().EmptyDict().Str("w").Tensor("0", 0, {3}, {}).SetItem().Stop();
  ExpectInputError(q.bytes, "1 sizes but 0 strides");
  // A size that is not an int.
  PickleBytes r;
  r.Proto().EmptyDict().Str("w").TensorRaw("0", "K\x00"s, "(X\x01\x00\x00\x00xt"s, "(K\x01t");
  r.SetItem().Stop();
  ExpectInputError(r.bytes, "non-int");
  // An offset that is not an int.
  PickleBytes s;
  s.Proto().EmptyDict().Str("w").TensorRaw("0", "N", "(K\x01t", "(K\x01t").SetItem().Stop();
  ExpectInputError(s.bytes, "bad tensor record");
  // LONG1 wider than 64 bits.
  ExpectInputError("\x80\x02}X\x01\x00\x00\x00\x61\x8a\x09"s + std::string(9, '\x01') + "s.",
                   "LONG1");
}

TEST(PickleReader, GlobalNamesCannotGrowWithoutBound) {
  // SHORT_BINUNICODE "a", then 40 x (DUP, STACK_GLOBAL): each pair doubles the
  // global's name, so these 85 bytes once asked for a 2^40-byte string (found
  // reading the parser for its fuzz target; also fuzz/regression/pickle/).
  std::string bytes("\x80\x02\x8c\x01\x61", 5);
  for (int k = 0; k < 40; ++k) bytes += "2\x93";
  bytes += ".";
  ExpectInputError(bytes, "global name longer than 4096");
}

}  // namespace
}  // namespace rbpsim::pose
