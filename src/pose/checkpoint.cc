#include "pose/checkpoint.h"

#include <caffe2/serialize/inline_container.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <torch/csrc/jit/serialization/import_read.h>
#include <torch/csrc/jit/serialization/pickle.h>

#include <new>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "pose/pickle_reader.h"
#include "pose/torch_archive.h"

namespace rbpsim::pose {
namespace {

constexpr const char* kFormat = "rbpsim-posenet";
constexpr int kFormatVersion = 1;

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

std::string ShapeString(c10::IntArrayRef shape) {
  return fmt::format("[{}]", fmt::join(shape, ", "));
}

torch::ScalarType StorageDtype(const std::string& type, const std::string& where) {
  if (type == "FloatStorage") return torch::kFloat;
  if (type == "DoubleStorage") return torch::kDouble;
  if (type == "HalfStorage") return torch::kHalf;
  if (type == "LongStorage") return torch::kLong;
  if (type == "IntStorage") return torch::kInt;
  if (type == "BoolStorage") return torch::kBool;
  if (type == "ByteStorage") return torch::kByte;
  ThrowInputError("{}: unsupported tensor storage type {}", where, type);
}

std::string List(const std::vector<std::string>& keys) {
  const size_t show = std::min<size_t>(keys.size(), 12);
  std::string s = fmt::format("{}", fmt::join(keys.begin(), keys.begin() + show, ", "));
  if (keys.size() > show) s += fmt::format(", ... ({} in all)", keys.size());
  return s;
}

}  // namespace

std::string LoadReport::Summary() const {
  std::string s =
      fmt::format("{} loaded, {} skipped (seman_encoder)", loaded.size(), skipped.size());
  if (!missing.empty()) s += fmt::format("; missing: {}", List(missing));
  if (!unexpected.empty()) s += fmt::format("; unexpected: {}", List(unexpected));
  if (!mismatched.empty()) s += fmt::format("; shape mismatch: {}", List(mismatched));
  return s;
}

std::map<std::string, torch::Tensor> NamedState(PoseNet9D& net) {
  std::map<std::string, torch::Tensor> state;
  for (const auto& p : net->named_parameters()) state[p.key()] = p.value();
  for (const auto& b : net->named_buffers()) state[b.key()] = b.value();
  return state;
}

LoadReport LoadOfficialStateDict(PoseNet9D& net, const std::string& path, bool strict) {
  if (!fs::exists(path)) ThrowInputError("{}: weights file not found", path);
  std::unique_ptr<caffe2::serialize::PyTorchStreamReader> reader;
  std::vector<std::pair<std::string, PickledTensor>> entries;
  try {
    // Every size the file declares is checked before LibTorch allocates it.
    entries = CheckTorchArchiveFile(path);
    reader = std::make_unique<caffe2::serialize::PyTorchStreamReader>(path);
  } catch (const c10::Error& e) {
    ThrowInputError(
        "{}: cannot read as a torch.save zip archive (truncated, or the legacy pre-1.6 format?): "
        "{}",
        path, e.what_without_backtrace());
  } catch (const std::bad_alloc&) {  // a record size beyond memory in the zip directory
    ThrowInputError(
        "{}: cannot read as a torch.save zip archive: it declares more data than "
        "fits in memory (corrupt file?)",
        path);
  }

  auto state = NamedState(net);
  LoadReport report;
  struct ToCopy {
    torch::Tensor dst;
    const PickledTensor* t;
    std::string name;
  };
  std::vector<ToCopy> to_copy;
  std::set<std::string> seen;
  for (const auto& [raw_name, t] : entries) {
    std::string name = StartsWith(raw_name, "module.") ? raw_name.substr(7) : raw_name;
    if (StartsWith(name, "seman_encoder.")) {
      report.skipped.push_back(name);
      continue;
    }
    const std::string key = StartsWith(name, "posenet.") ? name.substr(8) : "";
    auto it = key.empty() ? state.end() : state.find(key);
    if (it == state.end()) {
      report.unexpected.push_back(name);
      continue;
    }
    seen.insert(key);
    if (it->second.sizes() != c10::IntArrayRef(t.shape)) {
      report.mismatched.push_back(fmt::format("{}: file {} vs network {}", name,
                                              ShapeString(t.shape),
                                              ShapeString(it->second.sizes())));
      continue;
    }
    to_copy.push_back({it->second, &t, name});
    report.loaded.push_back(name);
  }
  for (const auto& [key, tensor] : state) {
    if (!seen.count(key)) report.missing.push_back("posenet." + key);
  }
  if (strict && !report.ok())
    ThrowInputError("{}: state_dict does not match the network: {}", path, report.Summary());

  torch::NoGradGuard no_grad;
  try {
    std::map<std::string, std::pair<at::DataPtr, size_t>> storages;
    for (auto& [dst, t, name] : to_copy) {
      const auto dtype = StorageDtype(t->storage_type, path);
      const std::string record = "data/" + t->storage_key;
      auto sit = storages.find(t->storage_key);
      if (sit == storages.end()) {  // storages may be shared by several tensors
        if (!reader->hasRecord(record))
          ThrowInputError("{}: missing storage record {}", path, record);
        auto [data, size] = reader->getRecord(record);
        sit = storages.emplace(t->storage_key, std::make_pair(std::move(data), size)).first;
      }
      const size_t bytes = sit->second.second;
      const int64_t elements = static_cast<int64_t>(bytes / c10::elementSize(dtype));
      if (dst.numel() > 0 && !FitsStorage(*t, elements)) {
        ThrowInputError(
            "{}: tensor {} (storage {}, offset {}, size {}, stride {}) lies outside its storage "
            "of {} elements (truncated file?)",
            path, name, t->storage_key, t->storage_offset, ShapeString(t->shape),
            ShapeString(t->stride), elements);
      }
      const auto storage = torch::from_blob(sit->second.first.get(), {elements},
                                            torch::TensorOptions().dtype(dtype));
      dst.copy_(storage.as_strided(t->shape, t->stride, t->storage_offset).to(dst.scalar_type()));
    }
  } catch (const c10::Error& e) {
    ThrowInputError("{}: cannot read tensor data (truncated file?): {}", path,
                    e.what_without_backtrace());
  }
  return report;
}

void SaveCheckpoint(PoseNet9D& net, const std::map<std::string, std::string>& metadata,
                    const std::string& path) {
  nlohmann::ordered_json header;
  header["format"] = kFormat;
  header["version"] = kFormatVersion;
  header["config"] = nlohmann::json::parse(net->config.ToJson());
  header["metadata"] = metadata;
  c10::Dict<std::string, torch::Tensor> tensors;
  for (const auto& [key, t] : NamedState(net)) tensors.insert(key, t.detach().contiguous());
  c10::impl::GenericDict root(c10::StringType::get(), c10::AnyType::get());
  root.insert("header", header.dump());
  root.insert("tensors", tensors);
  const std::vector<char> bytes = torch::pickle_save(root);
  WriteFileAtomic(path, std::string_view(bytes.data(), bytes.size()));
}

namespace {

// torch::pickle_save output (a zip archive, like torch.save's); an official
// state_dict reads back as None here (LibTorch's unpickler drops OrderedDicts).
c10::IValue ReadPickle(const std::string& path) {
  if (!fs::exists(path)) ThrowInputError("{}: checkpoint not found", path);
  try {
    // LibTorch's unpickler allocates a string's declared length before reading
    // it, and rebuilds tensors without checking them against their storage: a
    // 1 kB mutant made it allocate 2.3 GB (fuzz_checkpoint,
    // fuzz/regression/checkpoint/declared_string_past_the_end).
    CheckTorchArchiveFile(path);
    // What torch::pickle_load does, but reading the file through LibTorch's
    // FileAdapter: pickle_load's VectorReader copies whatever range the zip
    // directory names without a bounds check, and a mutated checkpoint crashed
    // it (SIGSEGV in mz_zip_reader_init; found by fuzz_checkpoint,
    // fuzz/regression/checkpoint/zip_directory_past_end).
    caffe2::serialize::PyTorchStreamReader reader(path);
    return torch::jit::readArchiveAndTensors("data", /*pickle_prefix=*/"", /*tensor_prefix=*/"",
                                             c10::nullopt, c10::nullopt, c10::nullopt, reader);
  } catch (const c10::Error& e) {
    ThrowInputError("{}: not a readable rbpsim checkpoint (truncated?): {}", path,
                    e.what_without_backtrace());
  } catch (const std::bad_alloc&) {
    // LibTorch's unpickler allocates a string's declared length before reading
    // it (found by fuzz_checkpoint: a length of 2^31 - 1 in a 120 kB file).
    ThrowInputError(
        "{}: not a readable rbpsim checkpoint: it declares more data than fits in "
        "memory (corrupt file?)",
        path);
  }
}

bool IsRbpsimCheckpoint(const c10::IValue& root) {
  return root.isGenericDict() && root.toGenericDict().contains("header");
}

// With `expected`, a checkpoint holding another network is refused before that
// network is built (its widths come from the file).
Checkpoint FromPickle(const c10::IValue& root, const std::string& path,
                      const NetConfig* expected = nullptr);

}  // namespace

Checkpoint LoadCheckpoint(const std::string& path) { return FromPickle(ReadPickle(path), path); }

namespace {

Checkpoint FromPickleUnchecked(const c10::IValue& root, const std::string& path,
                               const NetConfig* expected);

// The pickle is outside input: a header that is not a string, "tensors" that is
// not a dict or an entry that is not a tensor makes LibTorch's IValue accessors
// throw c10::Error, which must be an InputError naming the file (issue 16).
Checkpoint FromPickle(const c10::IValue& root, const std::string& path, const NetConfig* expected) {
  try {
    return FromPickleUnchecked(root, path, expected);
  } catch (const c10::Error& e) {
    ThrowInputError("{}: not an rbpsim checkpoint (an entry has the wrong type): {}", path,
                    e.what_without_backtrace());
  }
}

Checkpoint FromPickleUnchecked(const c10::IValue& root, const std::string& path,
                               const NetConfig* expected) {
  if (!root.isGenericDict()) ThrowInputError("{}: not an rbpsim checkpoint", path);
  const auto dict = root.toGenericDict();
  if (!dict.contains("header") || !dict.contains("tensors")) {
    ThrowInputError("{}: not an rbpsim checkpoint (no header/tensors)", path);
  }
  Checkpoint ckpt;
  NetConfig config;
  try {
    const auto header = nlohmann::json::parse(dict.at("header").toStringRef());
    if (header.at("format") != kFormat) ThrowInputError("{}: format is not {}", path, kFormat);
    // get<int> of 1e300 would be undefined behaviour: compare as a double.
    const auto& version = header.at("version");
    if (!version.is_number_integer())
      ThrowInputError("{}: checkpoint version must be an integer, got {}", path, version.dump());
    if (version.get<double>() > kFormatVersion) {
      ThrowInputError("{}: checkpoint version {} is newer than this build ({})", path,
                      version.dump(), kFormatVersion);
    }
    config = NetConfig::FromJson(header.at("config").dump(), path);
    for (const auto& [k, v] : header.at("metadata").items())
      ckpt.metadata[k] = v.get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: bad checkpoint header: {}", path, e.what());
  }
  if (expected && !(config == *expected)) {
    ThrowInputError("{}: checkpoint holds a {} network ({}), expected {}", path, config.preset,
                    config.ToJson(), expected->ToJson());
  }
  ckpt.net = PoseNet9D(config);
  auto state = NamedState(ckpt.net);
  const auto tensors = dict.at("tensors").toGenericDict();
  torch::NoGradGuard no_grad;
  for (const auto& [key, dst] : state) {
    if (!tensors.contains(key)) ThrowInputError("{}: checkpoint lacks tensor \"{}\"", path, key);
    const auto src = tensors.at(key).toTensor();
    if (src.sizes() != dst.sizes()) {
      ThrowInputError("{}: tensor \"{}\" has shape {}, the network ({} preset) expects {}", path,
                      key, ShapeString(src.sizes()), config.preset, ShapeString(dst.sizes()));
    }
    dst.copy_(src);
  }
  for (const auto& entry : tensors) {
    if (!state.count(entry.key().toStringRef())) {
      ThrowInputError("{}: checkpoint has unexpected tensor \"{}\"", path,
                      entry.key().toStringRef());
    }
  }
  ckpt.net->eval();
  return ckpt;
}

}  // namespace

PoseNet9D LoadWeights(const std::string& path, const NetConfig& config) {
  if (!fs::exists(path)) ThrowInputError("{}: weights file not found", path);
  // Both formats are zip archives; an rbpsim checkpoint is a dict with a "header".
  c10::IValue root;
  try {
    root = ReadPickle(path);
  } catch (const InputError&) {
    // Not readable by LibTorch's unpickler: the official loader will say why.
  }
  if (!IsRbpsimCheckpoint(root)) {
    PoseNet9D net(config);
    LoadOfficialStateDict(net, path, /*strict=*/true);
    net->eval();
    return net;
  }
  return FromPickle(root, path, &config).net;
}

}  // namespace rbpsim::pose
