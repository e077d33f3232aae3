// The check of a weights file's zip archive before LibTorch reads it: the
// archives torch.save writes pass with their tensors; every size that could
// make LibTorch allocate or read beyond the file is an InputError naming it.
// Fixtures: fuzz/corpus/torch_archive (written by Python's torch.save: an
// rbpsim-layout checkpoint, stored and deflated, and an official-layout .pth).

#include "pose/torch_archive.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "core/error.h"
#include "core/fs.h"

namespace rbpsim::pose {
namespace {

using namespace std::string_literals;

std::string Fixture(const std::string& name) {
  return ReadFile(fs::path(RBPSIM_SOURCE_DIR) / "fuzz" / name);
}

void ExpectRefused(const std::string& file, const std::string& what) {
  try {
    CheckTorchArchive(file, "hostile.pth");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hostile.pth"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

void PutLe32(std::string& s, size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) s[at + k] = static_cast<char>((v >> (8 * k)) & 0xff);
}

// The central directory entry of record `name` (e.g. "data/0").
size_t DirectoryEntry(const std::string& zip, const std::string& name) {
  for (size_t at = zip.find("PK\x01\x02"); at != std::string::npos;
       at = zip.find("PK\x01\x02", at + 1)) {
    const size_t n = static_cast<uint8_t>(zip[at + 28]) | static_cast<uint8_t>(zip[at + 29]) << 8;
    const std::string entry = zip.substr(at + 46, n);
    if (entry.size() >= name.size() &&
        entry.compare(entry.size() - name.size(), name.size(), name) == 0)
      return at;
  }
  ADD_FAILURE() << "no record " << name;
  return 0;
}

TEST(TorchArchive, ReadsTheTensorsOfTorchSaveArchives) {
  for (const char* name : {"rbpsim_layout.ckpt", "rbpsim_layout_deflated.ckpt"}) {
    const auto tensors =
        CheckTorchArchive(Fixture(std::string("corpus/torch_archive/") + name), name);
    ASSERT_EQ(tensors.size(), 3u) << name;
    // torch::pickle_save's typed dicts (restore_type_tag) are looked through.
    EXPECT_EQ(tensors[0].first, "tensors.a.weight") << name;
    EXPECT_EQ(tensors[0].second.shape, (std::vector<int64_t>{2, 3}));
    EXPECT_EQ(tensors[0].second.stride, (std::vector<int64_t>{3, 1}));
    EXPECT_EQ(tensors[2].first, "tensors.bn.num_batches_tracked");
    EXPECT_TRUE(tensors[2].second.shape.empty());
    EXPECT_EQ(tensors[2].second.storage_type, "LongStorage");
  }
  const auto official = CheckTorchArchive(Fixture("corpus/torch_archive/wrapped_partial.pth"), "w");
  ASSERT_EQ(official.size(), 2u);
  EXPECT_EQ(official[0].first, "state_dict.module.posenet.ts.conv4.bias");
}

// fuzz_checkpoint's mutant: a BINUNICODE of 3,077,072,120 bytes in a 306-byte
// data.pkl, which LibTorch's unpickler allocated (2.3 GB) before finding the file short.
TEST(TorchArchive, DeclaredStringPastTheEndIsRefused) {
  ExpectRefused(Fixture("regression/torch_archive/declared_string_past_the_end.pth"),
                "unexpected end");
}

TEST(TorchArchive, RecordSizesMustFitTheFile) {
  const std::string good = Fixture("corpus/torch_archive/rbpsim_layout.ckpt");
  // A stored record declaring 2 GiB uncompressed, or 2 GiB stored: getRecord
  // would allocate what the directory says.
  std::string z = good;
  PutLe32(z, DirectoryEntry(z, "data/0") + 24, 0x80000000u);
  ExpectRefused(z, "more than its");
  z = good;
  const size_t entry = DirectoryEntry(z, "data/0");
  PutLe32(z, entry + 20, 0x80000000u);
  PutLe32(z, entry + 24, 0x80000000u);
  ExpectRefused(z, "lies past the end");
  // A deflated record declaring more than deflate's 1032:1 can hold.
  z = Fixture("corpus/torch_archive/rbpsim_layout_deflated.ckpt");
  PutLe32(z, DirectoryEntry(z, "data.pkl") + 24, 0x7fffffffu);
  ExpectRefused(z, "more than its");
  // ... or a plausible size its bytes do not inflate to.
  z = Fixture("corpus/torch_archive/rbpsim_layout_deflated.ckpt");
  const size_t pkl = DirectoryEntry(z, "data.pkl");
  const uint32_t size = static_cast<uint8_t>(z[pkl + 24]) | static_cast<uint8_t>(z[pkl + 25]) << 8;
  PutLe32(z, pkl + 24, size + 1);
  ExpectRefused(z, "does not inflate");
  // A compression method miniz cannot read.
  z = good;
  z[DirectoryEntry(z, "data/0") + 10] = 12;  // bzip2
  ExpectRefused(z, "compression method 12");
  // Two entries of one name: the one checked might not be the one LibTorch reads.
  z = good;
  z[DirectoryEntry(z, "data/1") + 46 + std::string("rbpsim_layout/data/").size()] = '0';
  ExpectRefused(z, "record rbpsim_layout/data/0 appears twice");
  // A local header offset outside the file.
  z = good;
  PutLe32(z, DirectoryEntry(z, "data/1") + 42, 0x7ffffff0u);
  ExpectRefused(z, "lies past the end");
}

void PutLe64(std::string& s, size_t at, uint64_t v) {
  PutLe32(s, at, static_cast<uint32_t>(v));
  PutLe32(s, at + 4, static_cast<uint32_t>(v >> 32));
}

TEST(TorchArchive, DamagedDirectoriesAreRefused) {
  ExpectRefused("", "not a zip archive");
  // Python's zipfile writes the plain end record only.
  const std::string plain = Fixture("corpus/torch_archive/rbpsim_layout_deflated.ckpt");
  ASSERT_EQ(plain.find("PK\x06\x06"), std::string::npos);
  ExpectRefused(plain.substr(0, plain.size() / 2), "no end of central directory");
  const size_t end = plain.rfind("PK\x05\x06");
  std::string z = plain;
  PutLe32(z, end + 16, static_cast<uint32_t>(z.size()));  // the directory past the end
  ExpectRefused(z, "lies past the end");
  z = plain;
  z[end + 10] = static_cast<char>(0xfe);  // more entries than the directory holds
  ExpectRefused(z, "entries cannot fit");
  z = plain;
  PutLe32(z, end + 16, 0xffffffffu);  // "see zip64" without a zip64 record
  ExpectRefused(z, "zip64 sizes without a zip64 record");
  // PyTorchStreamWriter writes a zip64 record too, and it is the one read.
  const std::string torch = Fixture("corpus/torch_archive/rbpsim_layout.ckpt");
  const size_t end64 = torch.rfind("PK\x06\x06");
  ASSERT_NE(end64, std::string::npos);
  z = torch;
  PutLe64(z, end64 + 48, z.size());
  ExpectRefused(z, "lies past the end");
  z = torch;
  PutLe64(z, end64 + 32, uint64_t{1} << 40);
  ExpectRefused(z, "entries cannot fit");
  z = torch;
  PutLe64(z, torch.rfind("PK\x06\x07") + 8, uint64_t{1} << 62);  // the locator
  ExpectRefused(z, "zip64 end of central directory");
}

TEST(TorchArchive, TensorsMustLieInsideAStorageRecord) {
  // a.bias: persistent id (..., "1", ..., 2) BINPERSID, then offset BININT1 0.
  const std::string good = Fixture("corpus/torch_archive/rbpsim_layout.ckpt");
  const size_t bias = good.find("a.bias");
  ASSERT_NE(bias, std::string::npos);
  const size_t offset = good.find("QK", bias);
  ASSERT_NE(offset, std::string::npos);
  std::string z = good;
  z[offset + 2] = 1;  // offset 1: its last element is element 2 of a 2-element storage
  ExpectRefused(z, "lies outside its storage of 2 elements");
  // LibTorch sizes a storage by its persistent id's element count (BININT1 2
  // before TUPLE and BINPERSID), not by the record: 0 made it rebuild a tensor
  // on no memory (SIGSEGV, fuzz_checkpoint), 3 would read past the record.
  const size_t numel = good.find("K\x02tq", bias);
  ASSERT_NE(numel, std::string::npos);
  for (char count : {0, 1, 3}) {
    z = good;
    z[numel + 1] = count;
    ExpectRefused(z, "storage 1 declares " + std::to_string(count) +
                         " elements, but record data/1 holds 8 bytes");
  }
  // A storage record that is not in the archive.
  z = good;
  const size_t key = good.find(
      "X\x01\x00\x00\x00"
      "1"s,
      bias);
  ASSERT_NE(key, std::string::npos);
  z[key + 5] = '7';
  ExpectRefused(z, "missing storage record data/7");
}

TEST(TorchArchive, FitsStorageChecksEveryElement) {
  PickledTensor t;
  t.shape = {2, 3};
  t.stride = {3, 1};
  EXPECT_TRUE(FitsStorage(t, 6));
  EXPECT_FALSE(FitsStorage(t, 5));
  t.storage_offset = 1;
  EXPECT_FALSE(FitsStorage(t, 6));
  t.storage_offset = 0;
  t.stride = {0x4000000000000000, 1};  // (2 - 1) * stride fits, the sum does not overflow
  EXPECT_FALSE(FitsStorage(t, 6));
  t.shape = {5, 3};
  t.stride = {0x3333333333333334, 1};  // 4 * stride wraps in int64
  EXPECT_FALSE(FitsStorage(t, 6));
  t.shape = {0, 3};  // no elements: fits any storage
  EXPECT_TRUE(FitsStorage(t, 0));
  t.shape = {2};
  t.stride = {};
  EXPECT_FALSE(FitsStorage(t, 6));
}

}  // namespace
}  // namespace rbpsim::pose
