// `rbpsim coverage`: how well a training suite's shape augmentation covers a
// test suite's shapes and conditions (src/coverage/README.md). For each
// category and each distinct test shape distribution of the test suite's
// cells, M test shapes are compared with K shapes of the training
// distribution under each augmentation; the condition factors are compared as
// ranges. Writes coverage.json and coverage.html into --out, assembled in a
// staging folder (nothing is left behind on error).

#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/log.h"
#include "coverage/coverage_doc.h"
#include "coverage/suite_coverage.h"
#include "scene/suite.h"

namespace rbpsim::app {
namespace {

// Reference shapes draw from Rng::Derive(seed, {kReferenceStream, c, j, ...});
// test shapes from their group's stream (suite_coverage.h).
constexpr uint64_t kReferenceStream = 0xc07e'0001;

struct CoverageOptions {
  std::string train, test, out;
  std::string aug = "all";   ///< none | linear | nonlinear | all
  int references = 256;      ///< K per category and augmentation (README: convergence)
  int tests = 32;            ///< M per category and test group
  int dense_points = 8192;   ///< surface samples per shape (tree)
  int query_points = 1024;   ///< samples used as queries
  int64_t seed = -1;         ///< -1: the test suite's seed
  std::string categories = "all";
};

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<int> Prefixes(int k) {
  std::vector<int> out;
  for (int p = 16; p < k; p *= 2) out.push_back(p);
  out.push_back(k);
  return out;
}

void RunCoverage(const CoverageOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  // Flags first, so a bad flag fails before any file is read.
  std::vector<shapes::DeformMode> augs;
  if (o.aug == "all") {
    augs = {shapes::DeformMode::kNone, shapes::DeformMode::kLinear, shapes::DeformMode::kNonLinear};
  } else {
    augs = {coverage::ParseAugmentation(o.aug)};
  }
  if (o.references < 1 || o.references > 100000)
    ThrowInputError("--references must be in [1, 100000], got {}", o.references);
  if (o.tests < 1 || o.tests > 100000) ThrowInputError("--tests must be in [1, 100000], got {}", o.tests);
  coverage::SamplingOptions sampling;
  sampling.dense_points = o.dense_points;
  sampling.query_points = o.query_points;
  sampling.screen_points = std::min(32, o.query_points);
  sampling.prefixes = Prefixes(o.references);
  sampling.floor_shapes = std::min(8, o.tests);
  if (o.dense_points > 1000000) ThrowInputError("--points must be at most 1000000, got {}", o.dense_points);
  try {
    sampling.Check();
  } catch (const InputError& e) {
    ThrowInputError("--points / --queries: {}", e.what());
  }
  std::vector<Category> categories;
  if (o.categories == "all") {
    categories.assign(kAllCategories.begin(), kAllCategories.end());
  } else {
    categories.push_back(ParseCategory(o.categories));
  }
  const scene::Suite train = scene::LoadSuite(o.train);
  const scene::Suite test = scene::LoadSuite(o.test);
  const uint64_t seed = o.seed >= 0 ? static_cast<uint64_t>(o.seed) : test.seed;
  CheckReplaceableOutput(o.out, "coverage.json");
  StagingDir staging(o.out);
  ThreadLimit limit(Globals().threads);

  const std::vector<shapes::ShapeInstance> train_meshes = coverage::ImportSuiteMeshes(train);
  const std::vector<shapes::ShapeInstance> test_meshes = coverage::ImportSuiteMeshes(test);
  coverage::CoverageRun run;
  run.train_suite = o.train;
  run.test_suite = o.test;
  run.seed = seed;
  run.references = o.references;
  run.tests_per_group = o.tests;
  run.sampling = sampling;
  double t_refs = 0, t_tests = 0, t_search = 0;
  for (const Category c : categories) {
    // Test shapes: every distinct distribution of the test cells.
    auto t0 = std::chrono::steady_clock::now();
    const std::vector<coverage::ShapeGroup> groups = coverage::TestShapeGroups(test, c, test_meshes);
    std::vector<std::vector<coverage::ShapeSample>> tests, floors;
    for (const coverage::ShapeGroup& g : groups) {
      tests.push_back(coverage::DrawShapes(g.distribution, c, seed, g.stream, o.tests, sampling));
      floors.push_back(coverage::DrawShapes(g.distribution, c, seed, g.stream, sampling.floor_shapes, sampling,
                                            coverage::kSecondSurfaceKey));
    }
    t_tests += Seconds(t0);
    for (const shapes::DeformMode aug : augs) {
      t0 = std::chrono::steady_clock::now();
      const std::vector<coverage::ShapeSample> refs =
          coverage::DrawShapes(coverage::TrainDistribution(train, aug, train_meshes), c, seed, kReferenceStream,
                               o.references, sampling);
      t_refs += Seconds(t0);
      for (size_t g = 0; g < groups.size(); ++g) {
        t0 = std::chrono::steady_clock::now();
        coverage::ShapeEntry e;
        e.aug = coverage::AugmentationName(aug);
        e.group_key = groups[g].key;
        e.group_label = groups[g].label;
        e.cells = groups[g].cells;
        e.result = coverage::CompareShapes(c, refs, tests[g], floors[g], sampling);
        const double dt = Seconds(t0);
        t_search += dt;
        double mmd = 0;
        for (const double d : e.result.chamfer) mmd += d / static_cast<double>(e.result.chamfer.size());
        fmt::print("{:7s} aug {:9s} {:40s} MMD {:.4f}  floor {:.4f}  ({:.1f} s)\n", CategoryName(c), e.aug,
                   e.group_label, mmd, e.result.sampling_floor, dt);
        std::fflush(stdout);
        run.shapes.push_back(std::move(e));
      }
    }
  }
  for (const shapes::DeformMode aug : augs)
    run.conditions.push_back({coverage::AugmentationName(aug), coverage::CompareConditions(train, test, aug)});
  run.timing_s = {{"reference_shapes", t_refs}, {"test_shapes", t_tests}, {"nearest_search", t_search},
                  {"total", Seconds(t_start)}, {"threads", Globals().threads}};
  const nlohmann::json doc = coverage::CoverageJson(run);
  WriteFileAtomic(staging.staging() / "coverage.json", doc.dump(1) + "\n");
  WriteFileAtomic(staging.staging() / "coverage.html", coverage::CoverageHtml(doc));
  staging.Commit();
  int flagged = 0;
  for (const auto& a : run.conditions)
    for (const auto& f : a.factors) flagged += f.Flagged();
  fmt::print("wrote {}/coverage.json and coverage.html ({} shape comparisons, {} flagged condition cells, "
             "{:.1f} s)\n", o.out, run.shapes.size(), flagged, Seconds(t_start));
}

}  // namespace

void AddCoverageCommand(CLI::App& app) {
  auto options = std::make_shared<CoverageOptions>();
  CLI::App* cmd = app.add_subcommand(
      "coverage", "How well a training augmentation covers a test suite's shapes and conditions");
  cmd->add_option("--train", options->train, "Training suite (YAML)")->required();
  cmd->add_option("--test", options->test, "Test suite (YAML)")->required();
  cmd->add_option("--aug", options->aug,
                  "Augmentation replacing the training suite's deformation type: none, linear, "
                  "nonlinear (A1; A2 for laptops) or all (each of the three)")
      ->capture_default_str();
  cmd->add_option("--out", options->out, "Output folder (replaced atomically)")->required();
  cmd->add_option("--references", options->references, "K: training shapes per category and augmentation")
      ->capture_default_str();
  cmd->add_option("--tests", options->tests, "M: test shapes per category and test shape group")
      ->capture_default_str();
  cmd->add_option("--points", options->dense_points, "Surface samples per shape (the k-d tree)")
      ->capture_default_str();
  cmd->add_option("--queries", options->query_points, "Samples per shape used as Chamfer queries")
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "Seed (default: the test suite's)");
  cmd->add_option("--category", options->categories, "One category, or all")->capture_default_str();
  cmd->callback([options] { RunCoverage(*options); });
}

}  // namespace rbpsim::app
