#pragma once
// Scratch folders of the tests under the system temp dir (TMPDIR; ctest gives
// each test its own, cmake/RbpsimHelpers.cmake). A folder is emptied when a
// test asks for it, not afterwards, so a rerun starts clean and the files of
// the last run stay for a look.

#include <filesystem>
#include <string>

namespace rbpsim::testing {

/// `<tmp>/<name>`, emptied: removed with what an earlier run left, and created.
inline std::filesystem::path FreshTempDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// FreshTempDir(name) on the first call of the process, the same folder after.
inline const std::filesystem::path& ScratchDir(const std::string& name) {
  static const std::filesystem::path dir = FreshTempDir(name);
  return dir;
}

}  // namespace rbpsim::testing
