// `rbpsim info`: what this build has (modules, thread count, BLAS), so a user
// can see at once why something is slow or missing.

#include <dlfcn.h>
#include <fmt/format.h>

#include <filesystem>
#include <string>

#include "app/commands.h"
#include "core/category.h"
#include "core/log.h"

namespace rbpsim::app {
namespace {

// The BLAS this process's sgemm_ calls go to: the library that defines the
// symbol first in the global lookup scope, which is where LibTorch's (and any
// other library's) undefined sgemm_ binds. Reported as its real file, so
// LD_LIBRARY_PATH, LD_PRELOAD and the alternatives link all show as they act.
std::string BlasBackend() {
  void* sgemm = dlsym(RTLD_DEFAULT, "sgemm_");
  if (sgemm == nullptr) return "none loaded (no sgemm_ in this process)";
  Dl_info info{};
  if (dladdr(sgemm, &info) == 0 || info.dli_fname == nullptr) return "unknown (dladdr failed)";
  std::error_code ec;
  const auto file = std::filesystem::canonical(info.dli_fname, ec);
  std::string s = ec ? std::string(info.dli_fname) : file.string();
  // OpenBLAS says its version and kernel ("OpenBLAS 0.3.21 ... DYNAMIC_ARCH ... Haswell ...").
  if (void* lib = dlopen(info.dli_fname, RTLD_LAZY | RTLD_NOLOAD)) {
    using ConfigFn = const char* (*)();
    if (auto config = reinterpret_cast<ConfigFn>(dlsym(lib, "openblas_get_config")))
      s += fmt::format(" ({})", config());
    dlclose(lib);
  }
  return s;
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
  CLI::App* cmd =
      app.add_subcommand("info", "Print the build configuration, threads and BLAS backend");
  cmd->callback([] {
    // The BLAS line is LibTorch's: rbpsim does not load it (commands.h).
    if (BuildHasLibTorch()) RequireLibTorch("`rbpsim info`");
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
