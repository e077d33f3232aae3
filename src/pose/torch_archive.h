#pragma once
// The zip archive of torch.save and torch::pickle_save (an official .pth or an
// rbpsim checkpoint), checked before LibTorch reads it. LibTorch allocates what
// a file declares before it reads it: a record's size from the zip directory
// (PyTorchStreamReader::getRecord) and a string's length in data.pkl (its
// unpickler), and it rebuilds tensors from the pickle's offsets and strides
// without checking them against their storage. A 1 kB file could so make it
// allocate gigabytes or read outside a storage (issue 16). This module reads
// the zip directory and the pickle itself, without LibTorch, so the fuzz
// targets cover it in the torch-free sanitizer build.

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pose/pickle_reader.h"

namespace rbpsim::pose {

/// One entry of the zip directory, its sizes checked against the file.
struct ArchiveRecord {
  uint16_t method = 0;       ///< 0 stored, 8 deflated (all that LibTorch's miniz reads)
  uint64_t data_offset = 0;  ///< of the (compressed) bytes in the file
  uint64_t compressed_size = 0;
  uint64_t size = 0;  ///< uncompressed: what LibTorch allocates to read it
};

/// Records by name without the archive folder ("data.pkl", "data/0"), as
/// PyTorchStreamReader names them: the folder is that of the first entry.
/// Throws InputError naming `where` on a damaged directory, an entry outside
/// the file, or a declared size that its bytes cannot hold.
std::map<std::string, ArchiveRecord> ReadArchiveIndex(std::string_view file,
                                                      const std::string& where);

/// Bytes per element of a torch storage type ("FloatStorage" -> 4); throws
/// InputError naming `where` for a type rbpsim does not read.
int64_t StorageElementSize(const std::string& type, const std::string& where);

/// Whether every element of `t` (offset + sum of (size - 1) * stride) lies in a
/// storage of `elements` elements: lengths checked, no int64 overflow, no
/// negative offset or stride. True for a tensor without elements.
bool FitsStorage(const PickledTensor& t, int64_t elements);

/// The whole check: the directory, data.pkl read by rbpsim's pickle reader
/// (every declared length within the record), and every tensor inside a storage
/// record of the archive. Returns the tensors, as ParseStateDictPickle names them.
std::vector<std::pair<std::string, PickledTensor>> CheckTorchArchive(std::string_view file,
                                                                     const std::string& where);

/// CheckTorchArchive of the file at `path` (mapped, not read into memory).
std::vector<std::pair<std::string, PickledTensor>> CheckTorchArchiveFile(const std::string& path);

}  // namespace rbpsim::pose
