#pragma once
// File-system helpers that keep outputs whole: a file is written to a temporary
// name and renamed into place, and an output folder is assembled in a staging
// folder that is renamed only when complete. An interrupted or failed command
// therefore never leaves a half-written file or folder behind.

#include <filesystem>
#include <string>
#include <string_view>

namespace rbpsim {

namespace fs = std::filesystem;

/// Writes `bytes` to `path` through "path.tmp-<pid>" + rename. Throws InputError
/// naming the path when it cannot be written.
void WriteFileAtomic(const fs::path& path, std::string_view bytes);

/// Reads a whole file; throws InputError naming the path when it is missing or unreadable.
std::string ReadFile(const fs::path& path);

/// Throws InputError unless `out` is absent, an empty folder, or an earlier output
/// of the same command (a folder holding `marker`, e.g. "metrics.json"), so a
/// mistyped --out never wipes unrelated files.
void CheckReplaceableOutput(const fs::path& out, std::string_view marker);

/// A folder under construction. Files go into staging(); Commit() moves it to
/// the final path (replacing an existing folder of that name only if
/// `replace_existing`). Destroyed uncommitted, it removes the staging folder.
class StagingDir {
 public:
  explicit StagingDir(fs::path final_path, bool replace_existing = true);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  const fs::path& staging() const { return staging_; }
  const fs::path& final_path() const { return final_; }
  void Commit();

 private:
  fs::path final_;
  fs::path staging_;
  bool replace_existing_;
  bool committed_ = false;
};

}  // namespace rbpsim
