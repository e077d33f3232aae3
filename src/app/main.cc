// rbpsim: one binary, one subcommand per job (architecture.md, "The CLI").

// Compiled once per binary (src/app/CMakeLists.txt): rbpsim, and rbpsim-torch
// with RBPSIM_LINKS_LIBTORCH and the commands that need LibTorch.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "app/commands.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/heap.h"
#include "core/log.h"
#ifdef RBPSIM_HAVE_LIBTORCH_ESTIMATORS
#include "harness/libtorch_estimators.h"
#endif

namespace rbpsim::app {
namespace {

std::vector<std::string> g_command_line;  // main's argv, for RequireLibTorch

#if defined(RBPSIM_TORCH_BINARY)
// The command line again, as the binary beside this one.
[[noreturn]] void ExecTorchBinary(const std::string& what) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  const fs::path torch =
      (ec ? fs::path(g_command_line.at(0)) : self).parent_path() / RBPSIM_TORCH_BINARY;
  std::vector<char*> argv;  // argv[0] as given: "Usage: rbpsim ..."
  for (std::string& a : g_command_line) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  spdlog::default_logger()->flush();
  ::execv(torch.c_str(), argv.data());
  ThrowInputError("{} needs LibTorch, which rbpsim runs as {}: cannot run it ({})", what,
                  torch.string(), std::strerror(errno));
}

// A command of rbpsim-torch, listed here with its summary: its whole command
// line, --help included, goes to rbpsim-torch unparsed.
void AddLibTorchCommand(CLI::App& app, const char* name, const char* summary) {
  CLI::App* cmd = app.add_subcommand(name, summary);
  cmd->prefix_command();
  cmd->set_help_flag();
  cmd->fallthrough(false);  // --help and the global options too
  cmd->callback([name] { ExecTorchBinary(fmt::format("`rbpsim {}`", name)); });
}
#endif

}  // namespace

GlobalOptions& Globals() {
  static GlobalOptions options;
  return options;
}

bool LinksLibTorch() {
#ifdef RBPSIM_LINKS_LIBTORCH
  return true;
#else
  return false;
#endif
}

bool BuildHasLibTorch() {
#if defined(RBPSIM_LINKS_LIBTORCH) || defined(RBPSIM_TORCH_BINARY)
  return true;
#else
  return false;
#endif
}

void RequireLibTorch(const std::string& what) {
#if defined(RBPSIM_LINKS_LIBTORCH)
  (void)what;
#elif defined(RBPSIM_TORCH_BINARY)
  ExecTorchBinary(what);
#else
  ThrowInputError("{} needs LibTorch, which this build does not have (RBPSIM_WITH_TORCH=OFF)",
                  what);
#endif
}

}  // namespace rbpsim::app

int main(int argc, char** argv) {
  using namespace rbpsim;
  RetainFreedHeapMemory();
  app::g_command_line.assign(argv, argv + argc);
#ifdef RBPSIM_HAVE_LIBTORCH_ESTIMATORS
  harness::SetLibTorchEstimatorFactory(&harness::MakeLibTorchEstimator);
#endif
  CLI::App app{
      "rbpsim: synthetic-data validation harness for category-level 9-DoF pose estimation"};
  app.require_subcommand(1);
  app.fallthrough();
  auto& globals = app::Globals();
  app.add_option("--threads", globals.threads, "Worker threads (0 = all cores)")
      ->capture_default_str();
  app.add_option("--log-level", globals.log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str();
  app.parse_complete_callback([&globals] { SetupLogging(globals.log_level); });

  app::AddInfoCommand(app);
  // One block per module; keep them in the CLI table's order (architecture.md).
#ifdef RBPSIM_HAVE_SHAPES
  app::AddShapesCommand(app);
  app::AddPriorsCommand(app);
#endif
#ifdef RBPSIM_HAVE_SCENE
  app::AddRenderCommand(app);
#endif
#ifdef RBPSIM_HAVE_POSE
  app::AddPoseNetCommand(app);
#elif defined(RBPSIM_TORCH_BINARY)
  app::AddLibTorchCommand(app, "pose-net", app::kPoseNetSummary);
#endif
#ifdef RBPSIM_HAVE_EVAL
  app::AddEvalCommand(app);
  app::AddMergeCommand(app);
#endif
#ifdef RBPSIM_HAVE_REGRESS
  app::AddRegressCommand(app);
#endif
#ifdef RBPSIM_HAVE_COVERAGE
  app::AddCoverageCommand(app);
#endif
#ifdef RBPSIM_HAVE_REPORT
  app::AddReportCommand(app);
#endif
#ifdef RBPSIM_HAVE_TRAIN
  app::AddTrainCommand(app);
#elif defined(RBPSIM_TORCH_BINARY)
  app::AddLibTorchCommand(app, "train", app::kTrainSummary);
#endif
  app::AddBenchCommand(app);  // last in the CLI table; always built (sections per module)

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Help and version exit 0; usage errors are bad input: exit 2.
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
  return globals.exit_code;
}
