#pragma once
// Each subcommand lives in its own cmd_<name>.cc and registers itself on the
// top-level CLI11 app here. A command parses into an options struct and runs
// from its callback; bad input throws InputError, which main turns into exit 2.

#include <CLI/CLI.hpp>
#include <string>

#include "core/error.h"
#include "core/shard.h"

namespace rbpsim::app {

/// Options every command shares, filled before any callback runs.
struct GlobalOptions {
  int threads = 2;  ///< worker threads for TBB and LibTorch (0 = all cores)
  std::string log_level = "info";
  int exit_code = 0;  ///< main returns it when no exception escaped (regress: 1 = gate failed)
};
GlobalOptions& Globals();

/// Whether this binary links LibTorch (rbpsim-torch), and whether the build
/// has it at all (rbpsim-torch was built beside rbpsim; src/app/CMakeLists.txt).
bool LinksLibTorch();
bool BuildHasLibTorch();

/// Called first by a command (or an option of one) that needs LibTorch.
/// rbpsim-torch: returns. rbpsim: re-executes the whole command line as
/// rbpsim-torch, the file beside /proc/self/exe, and does not return; in a build
/// without LibTorch, or when that file cannot be run, throws InputError naming `what`.
void RequireLibTorch(const std::string& what);

// The summaries of rbpsim-torch's own commands, which rbpsim lists too.
inline constexpr const char* kTrainSummary =
    "Train RBP-Pose (two stages) on on-the-fly synthetic data, resumable";
inline constexpr const char* kPoseNetSummary =
    "Run RBP-Pose on one point cloud; print the raw outputs and R, t, s as JSON";

/// `--shard I/N` of render and eval: core/shard.h's parse, the flag named in the error.
inline Shard ParseShardFlag(const std::string& text) {
  try {
    return ParseShard(text);
  } catch (const InputError& e) {
    ThrowInputError("--shard: {}", e.what());
  }
}

void AddInfoCommand(CLI::App& app);
void AddShapesCommand(CLI::App& app);    // cmd_shapes.cc (RBPSIM_HAVE_SHAPES)
void AddPriorsCommand(CLI::App& app);    // cmd_priors.cc (RBPSIM_HAVE_SHAPES)
void AddRenderCommand(CLI::App& app);    // cmd_render.cc (RBPSIM_HAVE_SCENE)
void AddPoseNetCommand(CLI::App& app);   // cmd_pose_net.cc (RBPSIM_HAVE_POSE)
void AddEvalCommand(CLI::App& app);      // cmd_eval.cc (RBPSIM_HAVE_EVAL)
void AddMergeCommand(CLI::App& app);     // cmd_merge.cc (RBPSIM_HAVE_EVAL)
void AddReportCommand(CLI::App& app);    // cmd_report.cc (RBPSIM_HAVE_REPORT)
void AddRegressCommand(CLI::App& app);   // cmd_regress.cc (RBPSIM_HAVE_REGRESS)
void AddCoverageCommand(CLI::App& app);  // cmd_coverage.cc (RBPSIM_HAVE_COVERAGE)
void AddTrainCommand(CLI::App& app);     // cmd_train.cc (RBPSIM_HAVE_TRAIN)
void AddBenchCommand(CLI::App& app);     // cmd_bench.cc: one section per module

}  // namespace rbpsim::app
