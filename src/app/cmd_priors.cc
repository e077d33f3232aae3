// `rbpsim priors`: build the mean shape priors (6 x M points, NOCS frame) and
// mean sizes into a folder (default assets/priors), replaced atomically.

#include <fmt/format.h>

#include <chrono>

#include "app/commands.h"
#include "core/error.h"
#include "core/fs.h"
#include "shapes/priors.h"

namespace rbpsim::app {
namespace {

struct PriorsOptions {
  std::string out = "assets/priors";
  shapes::PriorBuildOptions build;
};

void RunPriors(const PriorsOptions& o) {
  o.build.Check();
  const auto t0 = std::chrono::steady_clock::now();
  const shapes::ShapePriors priors = shapes::BuildPriors(o.build);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CheckReplaceableOutput(o.out, "mean_sizes.json");
  StagingDir staging(o.out);
  shapes::SavePriors(priors, staging.staging());
  staging.Commit();
  for (Category c : kAllCategories) {
    const Vec3d s = priors[c].mean_size * 1000.0, r = MeanSizeReal(c) * 1000.0;
    fmt::print(
        "{:7s} mean size {:5.1f} x {:5.1f} x {:5.1f} mm (REAL275 {:3.0f} x {:3.0f} x {:3.0f})\n",
        CategoryName(c), s.x(), s.y(), s.z(), r.x(), r.y(), r.z());
  }
  fmt::print("built {} x {} points from {} instances per category in {:.1f} s; wrote {}\n",
             kNumCategories, o.build.num_points, o.build.instances_per_category, seconds, o.out);
}

}  // namespace

void AddPriorsCommand(CLI::App& app) {
  auto options = std::make_shared<PriorsOptions>();
  CLI::App* cmd = app.add_subcommand("priors", "Build mean shape priors and mean sizes");
  cmd->add_option("--out", options->out, "Output folder (replaced atomically)")
      ->capture_default_str();
  cmd->add_option("--instances", options->build.instances_per_category,
                  "Train-family instances averaged per category")
      ->capture_default_str();
  cmd->add_option("--points", options->build.num_points, "Points per prior (M)")
      ->capture_default_str();
  cmd->add_option("--triangles", options->build.target_triangles,
                  "Triangles of the averaged meshes")
      ->capture_default_str();
  cmd->add_option("--seed", options->build.seed, "Seed")->capture_default_str();
  cmd->callback([options] { RunPriors(*options); });
}

}  // namespace rbpsim::app
