// `rbpsim shapes`: generate category instances (train / held-out families,
// optional deformation) as .glb files plus manifest.json, assembled in a
// staging folder and moved into place only when complete.

#include <fmt/format.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/commands.h"
#include "core/error.h"
#include "core/fs.h"
#include "shapes/deform.h"
#include "shapes/generate.h"
#include "shapes/gltf_io.h"

namespace rbpsim::app {
namespace {

struct ShapesOptions {
  std::string category = "all";     ///< a category name or id, or "all"
  std::string family = "train";     ///< train | heldout
  int count = 4;                    ///< instances per category
  std::string deform = "none";      ///< none | linear | nonlinear (A1; A2 for laptops)
  std::string a1_ranges = "paper";  ///< paper | code
  uint64_t seed = 0;
  int triangles = 10000;  ///< target triangle count per instance
  std::string out;        ///< output folder (replaced when complete)
};

// An existing output folder is replaced only when it is an earlier output of
// this command (it holds `marker`) or empty, so a mistyped --out never wipes
// unrelated files.
void CheckReplaceable(const std::string& out, const char* marker) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) ThrowInputError("{}: exists and is not a folder", out);
  if (fs::exists(fs::path(out) / marker, ec) || fs::is_empty(out, ec)) return;
  ThrowInputError("{}: exists and holds no {}; refusing to replace it", out, marker);
}

void RunShapes(const ShapesOptions& o) {
  using namespace shapes;
  std::vector<Category> categories;
  if (o.category == "all") {
    categories.assign(kAllCategories.begin(), kAllCategories.end());
  } else {
    categories.push_back(ParseCategory(o.category));
  }
  const Family family = ParseFamily(o.family);
  const DeformMode mode = ParseDeformMode(o.deform);
  if (o.count < 0) ThrowInputError("--count must be >= 0, got {}", o.count);
  DeformationOptions deform_options;
  if (o.a1_ranges == "code") {
    deform_options.a1_ranges = A1Ranges::kReleasedCode;
  } else if (o.a1_ranges != "paper") {
    ThrowInputError("--a1-ranges must be paper or code, got \"{}\"", o.a1_ranges);
  }
  deform_options.Check();
  GeneratorOptions gen;
  gen.target_triangles = o.triangles;
  gen.Check();

  CheckReplaceable(o.out, "manifest.json");
  StagingDir staging(o.out);
  nlohmann::json instances = nlohmann::json::array();
  for (Category c : categories) {
    double generate_s = 0, export_s = 0;
    size_t triangles = 0;
    for (int i = 0; i < o.count; ++i) {
      const std::initializer_list<uint64_t> keys = {static_cast<uint64_t>(CategoryId(c)),
                                                    static_cast<uint64_t>(family),
                                                    static_cast<uint64_t>(i)};
      const auto t0 = std::chrono::steady_clock::now();
      Rng rng = Rng::Derive(o.seed, keys);
      ShapeInstance inst = Generate(c, family, rng, gen);
      if (mode != DeformMode::kNone) {
        Rng drng = Rng::Derive(o.seed ^ 0x5a17ULL, keys);
        inst = Deform(inst, SampleDeformation(c, mode, deform_options, drng), deform_options);
      }
      const auto t1 = std::chrono::steady_clock::now();
      const std::string file =
          fmt::format("{}_{}_{:04d}.glb", CategoryName(c), FamilyName(family), i);
      WriteGlb(staging.staging() / file, inst);
      const auto t2 = std::chrono::steady_clock::now();
      generate_s += std::chrono::duration<double>(t1 - t0).count();
      export_s += std::chrono::duration<double>(t2 - t1).count();
      triangles += inst.mesh.NumFaces();
      nlohmann::json entry = InstanceMetadata(inst);
      entry["file"] = file;
      entry["index"] = i;
      instances.push_back(entry);
    }
    if (o.count > 0) {
      fmt::print(
          "{:7s} {:3d} instances, {:6.0f} triangles each, {:6.2f} ms generate+deform, "
          "{:5.2f} ms export per instance\n",
          CategoryName(c), o.count, static_cast<double>(triangles) / o.count,
          1e3 * generate_s / o.count, 1e3 * export_s / o.count);
    }
  }
  nlohmann::json manifest = {{"format", "rbpsim-shapes-manifest"},
                             {"version", 1},
                             {"family", o.family},
                             {"deform", o.deform},
                             {"a1_ranges", o.a1_ranges},
                             {"seed", o.seed},
                             {"target_triangles", o.triangles},
                             {"instances", instances}};
  WriteFileAtomic(staging.staging() / "manifest.json", manifest.dump(2) + "\n");
  staging.Commit();
  fmt::print("wrote {} instances to {}\n", instances.size(), o.out);
}

}  // namespace

void AddShapesCommand(CLI::App& app) {
  auto options = std::make_shared<ShapesOptions>();
  CLI::App* cmd =
      app.add_subcommand("shapes", "Generate category instances as .glb files plus manifest.json");
  cmd->add_option("--category", options->category,
                  "bottle, bowl, camera, can, laptop, mug, 0-5 or all")
      ->capture_default_str();
  cmd->add_option("--family", options->family, "train or heldout")->capture_default_str();
  cmd->add_option("--count", options->count, "Instances per category")->capture_default_str();
  cmd->add_option(
         "--deform", options->deform,
         "none, linear (FS-Net box scaling) or nonlinear (A1; A2 lid rotation for laptops)")
      ->capture_default_str();
  cmd->add_option("--a1-ranges", options->a1_ranges, "A1 ranges: paper or code (released code)")
      ->capture_default_str();
  cmd->add_option("--seed", options->seed,
                  "Seed; instance i of category c uses Rng::Derive(seed, {c, family, i})")
      ->capture_default_str();
  cmd->add_option("--triangles", options->triangles, "Target triangles per instance")
      ->capture_default_str();
  cmd->add_option("--out", options->out, "Output folder (replaced atomically)")->required();
  cmd->callback([options] { RunShapes(*options); });
}

}  // namespace rbpsim::app
