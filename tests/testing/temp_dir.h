#pragma once
// A per-test-binary scratch folder under the system temp dir, emptied once on
// first use (so a rerun starts clean and the files stay for a look afterwards).

#include <filesystem>
#include <string>

namespace rbpsim::testing {

/// `<tmp>/<name>`, removed and recreated on the first call of the process.
inline const std::filesystem::path& ScratchDir(const std::string& name) {
  static const std::filesystem::path dir = [&] {
    const std::filesystem::path d = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

}  // namespace rbpsim::testing
