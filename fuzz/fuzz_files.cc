#include "fuzz_files.h"

#include <unistd.h>

#include <fstream>

namespace rbpsim::fuzz {

namespace {

// This process's scratch folder, removed when the process exits normally
// (libFuzzer calls exit() at the end of a run); a crash leaves it for a look.
struct ScratchRoot {
  fs::path path;
  ~ScratchRoot() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

}  // namespace

fs::path FreshScratch() {
  static const ScratchRoot root{[] {
    const fs::path base =
        fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    return base / ("rbpsim_fuzz_" + std::to_string(::getpid()));
  }()};
  std::error_code ec;
  fs::remove_all(root.path, ec);
  fs::create_directories(root.path);
  return root.path;
}

fs::path WriteScratchFile(const fs::path& dir, const std::string& name, std::string_view bytes) {
  const fs::path path = dir / name;
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

namespace {

bool SafeName(std::string_view name) {
  if (name.empty() || name.size() > 128 || name.front() == '/') return false;
  if (name.find("..") != std::string_view::npos) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-' || c == '/';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

std::vector<std::pair<std::string, std::string_view>> SplitFiles(std::string_view data) {
  std::vector<std::pair<std::string, std::string_view>> files;
  constexpr std::string_view kMarker = "@@ ";
  // Offsets of every marker that starts a line.
  std::vector<size_t> starts;
  for (size_t pos = 0; pos < data.size();) {
    const size_t hit = data.find(kMarker, pos);
    if (hit == std::string_view::npos) break;
    if (hit == 0 || data[hit - 1] == '\n') starts.push_back(hit);
    pos = hit + 1;
  }
  for (size_t i = 0; i < starts.size() && files.size() < 64; ++i) {
    const size_t name_begin = starts[i] + kMarker.size();
    const size_t eol = data.find('\n', name_begin);
    if (eol == std::string_view::npos) break;
    const size_t end = i + 1 < starts.size() ? starts[i + 1] - 1 : data.size();
    const std::string_view name = data.substr(name_begin, eol - name_begin);
    const std::string_view body = eol + 1 <= end ? data.substr(eol + 1, end - eol - 1) : "";
    if (SafeName(name)) files.emplace_back(std::string(name), body);
  }
  return files;
}

size_t WriteArchive(const fs::path& dir, std::string_view data) {
  size_t n = 0;
  for (const auto& [name, body] : SplitFiles(data)) {
    try {
      WriteScratchFile(dir, name, body);
      ++n;
    } catch (const fs::filesystem_error&) {
      // "a" then "a/b", or a name that is a folder already: not a file layout.
    }
  }
  return n;
}

}  // namespace rbpsim::fuzz
