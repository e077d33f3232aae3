#pragma once
// Writes a torch.save-style zip archive (data.pkl + data/<key> storages) from raw
// bytes, so tests can hand the checkpoint loader hostile pickles.

#include <caffe2/serialize/inline_container.h>

#include <map>
#include <string>

namespace rbpsim::pose::testing {

inline void WriteTorchArchive(const std::string& path, const std::string& pickle,
                              const std::map<std::string, std::string>& storages = {}) {
  caffe2::serialize::PyTorchStreamWriter writer(path);
  writer.writeRecord("data.pkl", pickle.data(), pickle.size());
  for (const auto& [key, bytes] : storages)
    writer.writeRecord("data/" + key, bytes.data(), bytes.size());
  writer.writeEndOfFile();
}

}  // namespace rbpsim::pose::testing
