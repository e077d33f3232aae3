// rbpsim: one binary, one subcommand per job (architecture.md, "The CLI").

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "app/commands.h"
#include "core/error.h"
#include "core/heap.h"
#include "core/log.h"

namespace rbpsim::app {

GlobalOptions& Globals() {
  static GlobalOptions options;
  return options;
}

}  // namespace rbpsim::app

int main(int argc, char** argv) {
  using namespace rbpsim;
  RetainFreedHeapMemory();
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
