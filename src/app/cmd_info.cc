// `rbpsim info`: what this build has (modules, thread count, BLAS), so a user
// can see at once why something is slow or missing.

#include <fmt/format.h>

#include <fstream>
#include <string>
#include <filesystem>

#include "app/commands.h"
#include "core/category.h"
#include "core/log.h"

namespace rbpsim::app {
namespace {

std::string BlasBackend() {
  // Debian selects libblas.so.3 through the alternatives system; LibTorch
  // links it, so this is the BLAS its matmuls run on.
  std::error_code ec;
  const auto target = std::filesystem::canonical("/usr/lib/x86_64-linux-gnu/libblas.so.3", ec);
  return ec ? "unknown (libblas.so.3 not found)" : target.string();
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("info", "Print the build configuration, threads and BLAS backend");
  cmd->callback([] {
    ThreadLimit limit(Globals().threads);
    fmt::print("rbpsim {}\n", RBPSIM_VERSION);
    fmt::print("threads: {}\n", limit.threads());
    fmt::print("blas: {}\n", BlasBackend());
    fmt::print("categories:");
    for (Category c : kAllCategories) fmt::print(" {}={}", CategoryId(c), CategoryName(c));
    fmt::print("\n");
  });
}

}  // namespace rbpsim::app
