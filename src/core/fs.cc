#include "core/fs.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "core/error.h"

namespace rbpsim {

void WriteFileAtomic(const fs::path& path, std::string_view bytes) {
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) ThrowInputError("{}: cannot open for writing", path.string());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    // close() flushes the stream buffer: a full disk or a file-size limit
    // (RLIMIT_FSIZE, EFBIG) often shows only there, and an unchecked close
    // would rename a truncated file into place as if it were whole.
    out.close();
    if (!out) {
      const int error = errno;  // EFBIG, ENOSPC, EIO, ... from the failed write
      std::error_code ignored;
      fs::remove(tmp, ignored);
      ThrowInputError("{}: write failed: {}", path.string(), std::strerror(error));
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    ThrowInputError("{}: cannot move into place: {}", path.string(), ec.message());
  }
}

std::string ReadFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) ThrowInputError("{}: no such file", path.string());
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowInputError("{}: cannot open for reading", path.string());
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void CheckReplaceableOutput(const fs::path& out, std::string_view marker) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) ThrowInputError("{}: exists and is not a folder", out.string());
  if (fs::exists(out / marker, ec) || fs::is_empty(out, ec)) return;
  ThrowInputError("{}: exists and holds no {}; refusing to replace it", out.string(), marker);
}

StagingDir::StagingDir(fs::path final_path, bool replace_existing)
    : final_(std::move(final_path)), replace_existing_(replace_existing) {
  if (final_.empty()) ThrowInputError("output folder must not be empty");
  fs::path parent = final_.has_parent_path() ? final_.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) ThrowInputError("{}: cannot create parent folder: {}", parent.string(), ec.message());
  if (!replace_existing_ && fs::exists(final_)) {
    ThrowInputError("{}: already exists", final_.string());
  }
  staging_ = parent / ("." + final_.filename().string() + ".staging-" + std::to_string(::getpid()));
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) ThrowInputError("{}: cannot create folder: {}", staging_.string(), ec.message());
}

StagingDir::~StagingDir() {
  if (!committed_) {
    std::error_code ignored;
    fs::remove_all(staging_, ignored);
  }
}

void StagingDir::Commit() {
  RBPSIM_CHECK(!committed_);
  std::error_code ec;
  if (fs::exists(final_)) {
    if (!replace_existing_) ThrowInputError("{}: already exists", final_.string());
    fs::remove_all(final_, ec);
    if (ec) ThrowInputError("{}: cannot replace: {}", final_.string(), ec.message());
  }
  fs::rename(staging_, final_, ec);
  if (ec) ThrowInputError("{}: cannot move output into place: {}", final_.string(), ec.message());
  committed_ = true;
}

}  // namespace rbpsim
