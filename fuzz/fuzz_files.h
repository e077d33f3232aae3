#pragma once
// Helpers shared by the fuzz targets (issue 16).
//
// Readers that take a path get the input written to a scratch folder first
// (/dev/shm when it exists: tmpfs, so a run costs no disk I/O). Readers of a
// folder (BOP, NOCS, eval folders) get a small archive instead: the input is a
// sequence of files, each introduced by a line "@@ relative/path"; everything
// up to the next such line is that file's content.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace rbpsim::fuzz {

namespace fs = std::filesystem;

/// This process's scratch folder, emptied by every call (created on the first) and
/// removed when the process exits normally.
fs::path FreshScratch();

/// Writes `bytes` to `dir / name` (parent folders created).
fs::path WriteScratchFile(const fs::path& dir, const std::string& name, std::string_view bytes);

/// The "@@ path" sections of `data`. Names are kept only when they are relative,
/// made of [A-Za-z0-9_.-/] and hold no ".." (at most 64 files, names <= 128 chars);
/// others are dropped, so an input never writes outside the scratch folder.
std::vector<std::pair<std::string, std::string_view>> SplitFiles(std::string_view data);

/// Writes the sections of `data` under `dir`; returns how many were written.
size_t WriteArchive(const fs::path& dir, std::string_view data);

inline std::string_view AsView(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace rbpsim::fuzz
