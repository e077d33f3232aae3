#include "pose/torch_archive.h"

#include <fcntl.h>
#include <fmt/ranges.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>

#include "core/error.h"

namespace rbpsim::pose {
namespace {

constexpr uint32_t kEndSignature = 0x06054b50;
constexpr uint32_t kZip64EndSignature = 0x06064b50;
constexpr uint32_t kZip64LocatorSignature = 0x07064b50;
constexpr uint32_t kDirectorySignature = 0x02014b50;
constexpr uint32_t kLocalSignature = 0x04034b50;
constexpr size_t kEndSize = 22;
constexpr size_t kZip64LocatorSize = 20;
constexpr size_t kZip64EndSize = 56;
constexpr size_t kDirectoryEntrySize = 46;
constexpr size_t kLocalHeaderSize = 30;
constexpr uint32_t kZip64Marker = 0xffffffff;
// Deflate cannot expand a byte to more than 1032 bytes (RFC 1951: a 258-byte
// match costs at least 2 bits); a record declaring more lies about its size.
constexpr uint64_t kMaxDeflateRatio = 1032;
// Far above any record of a pose network (the official checkpoint's largest
// storage is ~4 MB): a deflated record is inflated into a buffer of its declared size.
constexpr uint64_t kMaxRecordSize = uint64_t{1} << 30;

// Reads little-endian integers from `file`, every read bounds-checked.
class Bytes {
 public:
  Bytes(std::string_view file, const std::string& where) : file_(file), where_(where) {}

  uint64_t Le(uint64_t offset, int n) const {
    Need(offset, n, "a zip header");
    uint64_t v = 0;
    for (int k = n - 1; k >= 0; --k) v = (v << 8) | static_cast<uint8_t>(file_[offset + k]);
    return v;
  }
  std::string_view Slice(uint64_t offset, uint64_t n, const char* what) const {
    Need(offset, n, what);
    return file_.substr(offset, n);
  }
  void Need(uint64_t offset, uint64_t n, const char* what) const {
    if (offset > file_.size() || n > file_.size() - offset) {
      ThrowInputError(
          "{}: not a readable torch zip archive: {} at byte {} ({} bytes) lies past "
          "the end of the {}-byte file (truncated?)",
          where_, what, offset, n, file_.size());
    }
  }
  size_t size() const { return file_.size(); }

 private:
  std::string_view file_;
  const std::string& where_;
};

struct Directory {
  uint64_t offset = 0;
  uint64_t size = 0;
  uint64_t entries = 0;
};

// The end-of-central-directory record, searched from the end as miniz does,
// and its zip64 form where the plain one says "see zip64".
Directory FindDirectory(const Bytes& b, const std::string& where) {
  if (b.size() < kEndSize) ThrowInputError("{}: not a zip archive ({} bytes)", where, b.size());
  const uint64_t lowest = b.size() > kEndSize + 0xffff ? b.size() - kEndSize - 0xffff : 0;
  uint64_t end = b.size() - kEndSize;
  while (b.Le(end, 4) != kEndSignature) {
    if (end == lowest)
      ThrowInputError("{}: not a zip archive (no end of central directory)", where);
    --end;
  }
  Directory d{b.Le(end + 16, 4), b.Le(end + 12, 4), b.Le(end + 10, 2)};
  // Like miniz, the zip64 record wins wherever its locator points at one
  // (PyTorchStreamWriter always writes both).
  bool zip64 = false;
  if (end >= kZip64LocatorSize && b.Le(end - kZip64LocatorSize, 4) == kZip64LocatorSignature) {
    const uint64_t end64 = b.Le(end - kZip64LocatorSize + 8, 8);
    b.Need(end64, kZip64EndSize, "the zip64 end of central directory");
    if (b.Le(end64, 4) == kZip64EndSignature) {
      d = {b.Le(end64 + 48, 8), b.Le(end64 + 40, 8), b.Le(end64 + 32, 8)};
      zip64 = true;
    }
  }
  if (!zip64 && (d.offset == kZip64Marker || d.size == kZip64Marker || d.entries == 0xffff))
    ThrowInputError("{}: not a readable zip archive: zip64 sizes without a zip64 record", where);
  b.Need(d.offset, d.size, "the central directory");
  if (d.entries > d.size / kDirectoryEntrySize) {
    ThrowInputError("{}: not a readable zip archive: {} entries cannot fit a {}-byte directory",
                    where, d.entries, d.size);
  }
  return d;
}

// The zip64 "extra field" (id 1) holds, in this order, each of the uncompressed
// size, compressed size and local header offset whose 32-bit field is 0xffffffff.
void ReadZip64Extra(const Bytes& b, uint64_t extra, uint64_t extra_size, uint64_t* fields[3],
                    const std::string& where) {
  for (uint64_t at = extra; at + 4 <= extra + extra_size;) {
    const uint64_t id = b.Le(at, 2), n = b.Le(at + 2, 2);
    if (id == 1) {
      uint64_t field = at + 4;
      for (int k = 0; k < 3; ++k) {
        if (*fields[k] != kZip64Marker) continue;
        if (field + 8 > at + 4 + n)
          ThrowInputError("{}: not a readable zip archive: short zip64 extra field", where);
        *fields[k] = b.Le(field, 8);
        field += 8;
      }
      return;
    }
    at += 4 + n;
  }
  for (int k = 0; k < 3; ++k) {
    if (*fields[k] == kZip64Marker)
      ThrowInputError("{}: not a readable zip archive: zip64 sizes without their extra field",
                      where);
  }
}

// One record's bytes as LibTorch would allocate them; a deflated record (torch
// writes stored ones, but reads both) is inflated into a buffer of its
// declared size, which ReadArchiveIndex has bounded.
std::string RecordBytes(std::string_view file, const ArchiveRecord& r, const std::string& name,
                        const std::string& where) {
  const std::string_view raw = file.substr(r.data_offset, r.compressed_size);
  if (r.method == 0) return std::string(raw);
  std::string out(r.size, '\0');
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) ThrowInputError("{}: cannot inflate {}", where, name);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data()));
  z.avail_in = static_cast<uInt>(std::min<uint64_t>(raw.size(), UINT32_MAX));
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = inflate(&z, Z_FINISH);
  const uint64_t produced = z.total_out;
  inflateEnd(&z);
  if (rc != Z_STREAM_END || produced != r.size) {
    ThrowInputError("{}: the deflated record {} does not inflate to its declared {} bytes", where,
                    name, r.size);
  }
  return out;
}

class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat st {};
    if (fd_ < 0 || ::fstat(fd_, &st) != 0)
      ThrowInputError("{}: cannot open: {}", path, std::strerror(errno));
    if (!S_ISREG(st.st_mode)) ThrowInputError("{}: not a regular file", path);
    size_ = static_cast<size_t>(st.st_size);
    if (size_ == 0) return;
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd_, 0);
    if (p == MAP_FAILED) ThrowInputError("{}: cannot map: {}", path, std::strerror(errno));
    data_ = static_cast<const char*>(p);
  }
  ~MappedFile() {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
    if (fd_ >= 0) ::close(fd_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view view() const { return {data_ ? data_ : "", size_}; }

 private:
  int fd_ = -1;
  const char* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace

std::map<std::string, ArchiveRecord> ReadArchiveIndex(std::string_view file,
                                                      const std::string& where) {
  const Bytes b(file, where);
  const Directory dir = FindDirectory(b, where);
  std::map<std::string, ArchiveRecord> records;
  std::string folder;
  uint64_t at = dir.offset;
  for (uint64_t n = 0; n < dir.entries; ++n) {
    if (at + kDirectoryEntrySize > dir.offset + dir.size || b.Le(at, 4) != kDirectorySignature)
      ThrowInputError("{}: not a readable zip archive: directory entry {} is damaged", where, n);
    ArchiveRecord r;
    r.method = static_cast<uint16_t>(b.Le(at + 10, 2));
    r.compressed_size = b.Le(at + 20, 4);
    r.size = b.Le(at + 24, 4);
    uint64_t local = b.Le(at + 42, 4);
    const uint64_t name_size = b.Le(at + 28, 2), extra_size = b.Le(at + 30, 2);
    const uint64_t comment_size = b.Le(at + 32, 2);
    const std::string name(b.Slice(at + kDirectoryEntrySize, name_size, "a record name"));
    uint64_t* zip64_fields[3] = {&r.size, &r.compressed_size, &local};
    ReadZip64Extra(b, at + kDirectoryEntrySize + name_size, extra_size, zip64_fields, where);
    at += kDirectoryEntrySize + name_size + extra_size + comment_size;

    if (r.method != 0 && r.method != 8) {
      ThrowInputError(
          "{}: record {} uses zip compression method {} (torch reads stored and "
          "deflated records only)",
          where, name, r.method);
    }
    if ((r.method == 0 && r.size != r.compressed_size) ||
        (r.method == 8 && r.size / kMaxDeflateRatio > r.compressed_size + 1)) {
      ThrowInputError("{}: record {} declares {} bytes, more than its {} stored bytes can hold",
                      where, name, r.size, r.compressed_size);
    }
    b.Need(local, kLocalHeaderSize, "a local file header");
    if (b.Le(local, 4) != kLocalSignature)
      ThrowInputError("{}: not a readable zip archive: record {} has no local header", where, name);
    r.data_offset = local + kLocalHeaderSize + b.Le(local + 26, 2) + b.Le(local + 28, 2);
    b.Need(r.data_offset, r.compressed_size, "a record's data");
    if (r.size > kMaxRecordSize) {
      ThrowInputError(
          "{}: record {} declares {} bytes, more than the {} any checkpoint record "
          "may have",
          where, name, r.size, kMaxRecordSize);
    }

    // PyTorchStreamReader takes the archive folder from the first entry and
    // finds records only under it.
    if (n == 0) folder = name.substr(0, name.find('/') + 1);
    if (folder.empty() || name.compare(0, folder.size(), folder) != 0) continue;
    // A name twice: which entry miniz finds is not ours to predict, so the one
    // checked here might not be the one LibTorch reads.
    if (!records.emplace(name.substr(folder.size()), r).second)
      ThrowInputError("{}: not a readable zip archive: record {} appears twice", where, name);
  }
  return records;
}

int64_t StorageElementSize(const std::string& type, const std::string& where) {
  static const std::map<std::string, int64_t> sizes = {
      {"FloatStorage", 4}, {"DoubleStorage", 8}, {"HalfStorage", 2}, {"LongStorage", 8},
      {"IntStorage", 4},   {"BoolStorage", 1},   {"ByteStorage", 1}};
  const auto it = sizes.find(type);
  if (it == sizes.end()) ThrowInputError("{}: unsupported tensor storage type {}", where, type);
  return it->second;
}

bool FitsStorage(const PickledTensor& t, int64_t elements) {
  if (t.stride.size() != t.shape.size() || t.storage_offset < 0) return false;
  int64_t last = t.storage_offset;
  for (size_t d = 0; d < t.shape.size(); ++d) {
    if (t.shape[d] < 0 || t.stride[d] < 0) return false;
    if (t.shape[d] == 0) return true;  // no elements
    int64_t step = 0;
    if (__builtin_mul_overflow(t.shape[d] - 1, t.stride[d], &step) ||
        __builtin_add_overflow(last, step, &last))
      return false;
  }
  return last < elements;
}

std::vector<std::pair<std::string, PickledTensor>> CheckTorchArchive(std::string_view file,
                                                                     const std::string& where) {
  const auto records = ReadArchiveIndex(file, where);
  const auto pickle = records.find("data.pkl");
  if (pickle == records.end()) ThrowInputError("{}: not a torch.save archive (no data.pkl)", where);
  auto tensors = ParseStateDictPickle(RecordBytes(file, pickle->second, "data.pkl", where), where);
  for (const auto& [name, t] : tensors) {
    const auto storage = records.find("data/" + t.storage_key);
    if (storage == records.end())
      ThrowInputError("{}: missing storage record {}", where, "data/" + t.storage_key);
    const int64_t element_size = StorageElementSize(t.storage_type, where);
    const int64_t elements = static_cast<int64_t>(storage->second.size) / element_size;
    // LibTorch sizes the storage by the persistent id's count, not by the
    // record: a count of 0 made it rebuild a tensor on no memory (SIGSEGV in
    // copy_, fuzz/regression/checkpoint/storage_numel_zero).
    if (t.storage_numel >= 0 &&
        (t.storage_numel != elements ||
         static_cast<uint64_t>(elements * element_size) != storage->second.size)) {
      ThrowInputError(
          "{}: tensor {}: its storage {} declares {} elements, but record data/{} holds {} bytes "
          "({} elements of {} bytes)",
          where, name, t.storage_key, t.storage_numel, t.storage_key, storage->second.size,
          elements, element_size);
    }
    if (!FitsStorage(t, elements)) {
      ThrowInputError(
          "{}: tensor {} (storage {}, offset {}, size [{}], stride [{}]) lies outside its storage "
          "of {} elements (truncated file?)",
          where, name, t.storage_key, t.storage_offset, fmt::join(t.shape, ", "),
          fmt::join(t.stride, ", "), elements);
    }
  }
  return tensors;
}

std::vector<std::pair<std::string, PickledTensor>> CheckTorchArchiveFile(const std::string& path) {
  const MappedFile file(path);
  return CheckTorchArchive(file.view(), path);
}

}  // namespace rbpsim::pose
