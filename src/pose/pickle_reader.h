#pragma once
// A small reader for the pickle inside a torch.save zip archive (data.pkl),
// enough for state_dicts: nested dicts / OrderedDicts of tensors. LibTorch's own
// torch::pickle_load cannot read them (its unpickler turns every
// collections.OrderedDict into None), so rbpsim parses the pickle itself and
// LibTorch only supplies the storage records (pose/checkpoint.cc).
//
// Supported: pickle protocols 2-5 as written by torch.save; tensors rebuilt by
// torch._utils._rebuild_tensor_v2 (or _rebuild_tensor) from persistent-id storages.

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace rbpsim::pose {

struct PickledTensor {
  std::string storage_key;   ///< record name under data/ in the zip
  std::string storage_type;  ///< "FloatStorage", "LongStorage", ...
  /// Elements of the storage as its persistent id declares them (-1: not
  /// given). LibTorch sizes the storage by this, not by the record.
  int64_t storage_numel = -1;
  int64_t storage_offset = 0;  ///< in elements
  std::vector<int64_t> shape;
  std::vector<int64_t> stride;
};

/// Tensors in file order, with dotted names; a nested dict value contributes
/// "<key>.<inner key>" names (so {"state_dict": {...}} or {"model": {...}} work).
/// Non-tensor entries are ignored. Throws InputError naming `where` on a malformed pickle.
std::vector<std::pair<std::string, PickledTensor>> ParseStateDictPickle(std::string_view bytes,
                                                                        const std::string& where);

}  // namespace rbpsim::pose
