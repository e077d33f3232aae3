// rbpsim's own checkpoint format: round trip and clear errors; the official
// .pth loader on hostile archives.

#include "pose/checkpoint.h"

#include <gtest/gtest.h>
#include <torch/csrc/jit/serialization/pickle.h>

#include <functional>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "pickle_bytes.h"
#include "write_torch_archive.h"

namespace rbpsim::pose {
namespace {

fs::path Tmp(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("rbpsim_ckpt_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

NetConfig Small() {
  NetConfig c = NetConfig::Cpu();
  c.preset = "custom";
  c.num_points = 128;
  c.prior_points = 128;
  return c;
}

TEST(Checkpoint, RoundTripKeepsEveryTensorConfigAndMetadata) {
  torch::manual_seed(1);
  PoseNet9D net(Small());
  {
    torch::NoGradGuard g;
    net->rot_green->bn1->running_mean.normal_();
  }
  SaveCheckpoint(net, {{"stage", "1"}, {"note", "round trip"}}, Tmp("a.ckpt"));
  const Checkpoint back = LoadCheckpoint(Tmp("a.ckpt"));
  EXPECT_EQ(back.net->config, net->config);
  EXPECT_EQ(back.metadata.at("stage"), "1");
  EXPECT_EQ(back.metadata.at("note"), "round trip");
  auto a = NamedState(net);
  PoseNet9D loaded = back.net;
  auto b = NamedState(loaded);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [k, t] : a) EXPECT_TRUE(torch::equal(t, b.at(k))) << k;
  EXPECT_FALSE(back.net->is_training());
  // LoadWeights accepts it for the same config and refuses another.
  EXPECT_NO_THROW(LoadWeights(Tmp("a.ckpt").string(), Small()));
  EXPECT_THROW(LoadWeights(Tmp("a.ckpt").string(), NetConfig::Cpu()), InputError);
}

TEST(Checkpoint, TruncatedFileIsAnInputErrorNamingTheFile) {
  PoseNet9D net(Small());
  SaveCheckpoint(net, {}, Tmp("b.ckpt"));
  const std::string bytes = ReadFile(Tmp("b.ckpt"));
  WriteFileAtomic(Tmp("c.ckpt"), bytes.substr(0, bytes.size() - 1000));
  try {
    LoadCheckpoint(Tmp("c.ckpt"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.ckpt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadCheckpoint(Tmp("missing.ckpt")), InputError);
}

TEST(Checkpoint, WrongShapeNamesTheKey) {
  // Write a checkpoint whose stored config disagrees with one tensor.
  PoseNet9D net(Small());
  SaveCheckpoint(net, {}, Tmp("d.ckpt"));
  const auto root = torch::pickle_load([&] {
    const std::string s = ReadFile(Tmp("d.ckpt"));
    return std::vector<char>(s.begin(), s.end());
  }());
  auto dict = root.toGenericDict();
  auto tensors = dict.at("tensors").toGenericDict();
  tensors.insert_or_assign("ts.conv4.bias", torch::zeros({7}));
  const auto out = torch::pickle_save(root);
  WriteFileAtomic(Tmp("e.ckpt"), std::string_view(out.data(), out.size()));
  try {
    LoadCheckpoint(Tmp("e.ckpt"));
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("\"ts.conv4.bias\" has shape [7]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("expects [6]"), std::string::npos) << msg;
  }
  ASSERT_EQ(tensors.erase("ts.conv4.bias"), 1u);
  const auto out2 = torch::pickle_save(root);
  WriteFileAtomic(Tmp("f.ckpt"), std::string_view(out2.data(), out2.size()));
  try {
    LoadCheckpoint(Tmp("f.ckpt"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lacks tensor \"ts.conv4.bias\""), std::string::npos)
        << e.what();
  }
}

// An official-layout archive holding one tensor "posenet.ts.conv4.bias" (6 floats
// in the Small network) with the given storage offset and strides.
std::string BiasArchive(const std::string& name, int64_t offset, std::vector<int64_t> stride) {
  testing::PickleBytes p;
  p.Proto()
      .EmptyDict()
      .Str("posenet.ts.conv4.bias")
      .Tensor("0", offset, {6}, stride, /*storage_numel=*/6);
  p.SetItem().Stop();
  const std::string path = Tmp(name).string();
  testing::WriteTorchArchive(path, p.bytes, {{"0", std::string(6 * sizeof(float), '\0')}});
  return path;
}

void ExpectInputError(const std::function<void()>& load, const std::string& path,
                      const std::string& what) {
  try {
    load();
    FAIL() << path << " loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

// A checkpoint is outside input: entries of the wrong type must be InputErrors
// naming the file. Before, LibTorch's IValue accessors threw c10::Error out of
// LoadCheckpoint (the CLI's "internal error", exit 1) (issue 16).
TEST(Checkpoint, EntriesOfTheWrongTypeAreInputErrors) {
  PoseNet9D net(Small());
  SaveCheckpoint(net, {}, Tmp("g.ckpt"));
  const std::string saved = ReadFile(Tmp("g.ckpt"));
  int n = 0;
  auto expect_refused = [&](const std::function<void(c10::impl::GenericDict&)>& edit,
                            const std::string& what = "not an rbpsim checkpoint") {
    const c10::IValue root = torch::pickle_load(std::vector<char>(saved.begin(), saved.end()));
    auto dict = root.toGenericDict();
    edit(dict);
    const auto bytes = torch::pickle_save(root);
    const std::string path = Tmp("wrong_type_" + std::to_string(n++) + ".ckpt").string();
    WriteFileAtomic(path, std::string_view(bytes.data(), bytes.size()));
    ExpectInputError([&] { LoadCheckpoint(path); }, path, what);
    ExpectInputError([&] { LoadWeights(path, Small()); }, path, what);
  };
  expect_refused([](c10::impl::GenericDict& d) { d.insert_or_assign("header", int64_t{7}); });
  expect_refused([](c10::impl::GenericDict& d) { d.insert_or_assign("tensors", "x"); });
  expect_refused([](c10::impl::GenericDict& d) {
    d.at("tensors").toGenericDict().insert_or_assign("ts.conv4.bias", "not a tensor");
  });
  // get<int> of 1e300 was undefined behaviour (UBSan: float-cast-overflow).
  expect_refused(
      [](c10::impl::GenericDict& d) {
        auto header = nlohmann::json::parse(d.at("header").toStringRef());
        header["version"] = 1e300;
        d.insert_or_assign("header", header.dump());
      },
      "version must be an integer");
}

// LibTorch's unpickler allocates a string's declared length before reading it,
// so rbpsim checks every declared length first (pose/torch_archive.h).
// fuzz_checkpoint found these: an official-layout file with a BINUNICODE
// length of 2^31 - 1 (std::bad_alloc escaped LoadWeights where the allocation
// failed), and a 1,095-byte one declaring 3,077,072,120 bytes, which LibTorch
// allocated (2.3 GB) before finding the file short. The message is the
// check's, so LibTorch never read them.
TEST(Checkpoint, HugeDeclaredStringsAreRefusedBeforeLibTorchReadsThem) {
  for (const char* name : {"unicode_length_2g.pth", "declared_string_past_the_end.pth"}) {
    const std::string path = Tmp(name).string();
    WriteFileAtomic(path,
                    ReadFile(fs::path(RBPSIM_SOURCE_DIR) / "fuzz/regression/checkpoint" / name));
    ExpectInputError([&] { LoadCheckpoint(path); }, path, "cannot read the checkpoint pickle");
    ExpectInputError([&] { LoadWeights(path, Small()); }, path,
                     "cannot read the checkpoint pickle");
  }
}

// LibTorch rebuilds a tensor from the pickle's offset and strides without
// checking them against its storage: an rbpsim checkpoint whose tensor lies
// past its storage is refused before LibTorch reads it, not copied from beyond it.
TEST(Checkpoint, TensorsOutsideTheirStorageAreRefused) {
  PoseNet9D net(Small());
  SaveCheckpoint(net, {}, Tmp("h.ckpt"));
  std::string bytes = ReadFile(Tmp("h.ckpt"));
  // The first tensor's storage offset: BININT1 0 right after its BINPERSID 'Q'
  // and BINPUT (as torch::pickle_save writes it).
  const size_t pid = bytes.find("Q", bytes.find("_rebuild_tensor_v2"));
  ASSERT_NE(pid, std::string::npos);
  const size_t offset = bytes.find("K", pid);
  ASSERT_EQ(bytes[offset + 1], '\0');
  bytes[offset + 1] = 100;
  const std::string path = Tmp("offset_past_storage.ckpt").string();
  WriteFileAtomic(path, bytes);
  ExpectInputError([&] { LoadCheckpoint(path); }, path, "lies outside its storage");
  ExpectInputError([&] { LoadWeights(path, Small()); }, path, "lies outside its storage");
}

TEST(OfficialLoader, SelfReferencingDictIsAnInputError) {
  // d = {}; d["a"] = d (the pickle reader's Flatten used to recurse on it forever).
  const std::string path = Tmp("cycle.pth").string();
  testing::WriteTorchArchive(path, std::string("\x80\x02}q\x00X\x01\x00\x00\x00\x61h\x00s.", 15));
  PoseNet9D net(Small());
  ExpectInputError([&] { LoadOfficialStateDict(net, path); }, path, "reached twice");
  ExpectInputError([&] { LoadWeights(path, Small()); }, path, "reached twice");
}

TEST(OfficialLoader, TensorRecordsMustFitTheirStorage) {
  PoseNet9D net(Small());
  const auto lax = [&](const std::string& path) {
    return [&net, path] { LoadOfficialStateDict(net, path, /*strict=*/false); };
  };
  // No strides for a 1-D tensor: the loader indexed stride[0] of an empty list.
  std::string path = BiasArchive("no_stride.pth", 0, {});
  ExpectInputError(lax(path), path, "1 sizes but 0 strides");
  // (6 - 1) * 0x3333333333333334 wraps to 4 in int64: inside a 6-element storage
  // by the old unchecked sum, far outside it really.
  path = BiasArchive("wrapping_stride.pth", 0, {0x3333333333333334});
  ExpectInputError(lax(path), path, "lies outside its storage");
  path = BiasArchive("negative_offset.pth", -1, {1});
  ExpectInputError(lax(path), path, "lies outside its storage");
  path = BiasArchive("negative_stride.pth", 5, {-1});
  ExpectInputError(lax(path), path, "lies outside its storage");
  path = BiasArchive("past_the_end.pth", 1, {1});
  ExpectInputError(lax(path), path, "lies outside its storage");
  // The same record in bounds loads.
  path = BiasArchive("fits.pth", 0, {1});
  EXPECT_EQ(LoadOfficialStateDict(net, path, /*strict=*/false).loaded.size(), 1u);
}

}  // namespace
}  // namespace rbpsim::pose
