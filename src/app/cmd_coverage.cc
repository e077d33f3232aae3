// `rbpsim coverage`: how well a training suite's shape augmentation covers a
// test suite's shapes and conditions (src/coverage/README.md). For each
// category and each distinct test shape distribution of the test suite's
// cells, M test shapes are compared with K shapes of the training
// distribution under each augmentation; the condition factors are compared as
// ranges. With --estimator, the test suite is evaluated through src/harness
// and each object's pass/fail is related to its own shape's distance to the
// training shapes; with --axis, breaking points are searched (frames added
// near the crossing, src/coverage/breaking_point.h). Writes coverage.json and
// coverage.html into --out, assembled in a staging folder (nothing is left
// behind on error).

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "app/commands.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/log.h"
#include "core/parallel.h"
#include "coverage/accuracy.h"
#include "coverage/breaking_axes.h"
#include "coverage/coverage_doc.h"
#include "coverage/preview.h"
#include "coverage/suite_coverage.h"
#include "harness/estimators.h"
#include "harness/eval_loop.h"
#include "scene/suite.h"

namespace rbpsim::app {
namespace {

// Reference shapes draw from Rng::Derive(seed, {kReferenceStream, c, j, ...});
// test shapes from their group's stream (suite_coverage.h).
constexpr uint64_t kReferenceStream = 0xc07e'0001;

struct CoverageOptions {
  std::string train, test, out;
  std::string aug = "all";  ///< none | linear | nonlinear | all
  int references = 256;     ///< K per category and augmentation (README: convergence)
  int tests = 32;           ///< M per category and test group
  int dense_points = 8192;  ///< surface samples per shape (tree)
  int query_points = 1024;  ///< samples used as queries
  int64_t seed = -1;        ///< -1: the test suite's seed
  std::string categories = "all";
  // Accuracy against coverage and breaking points.
  harness::EstimatorOptions estimator;  ///< name empty: no accuracy study
  int eval_frames = 0;                  ///< accuracy: first N test frames (0 = all)
  bool no_accuracy = false;             ///< only breaking points
  std::string metric = "10deg5cm";
  double drop = 10.0;
  std::vector<std::string> axes;  ///< "all" = every sweep axis of the test suite
  double tolerance = 0.1;         ///< share of the searched range
  coverage::BreakingOptions breaking;
  int bootstrap = 1000;
  bool examples = true;
  std::string html_from;  ///< rebuild coverage.html from this coverage.json only
};

// The page again from a coverage.json (e.g. after the page's layout changed).
void RebuildPage(const CoverageOptions& o) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(ReadFile(o.html_from));
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: not JSON: {}", o.html_from, e.what());
  }
  std::string page;
  try {
    page = coverage::CoverageHtml(doc);
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: not a coverage.json: {}", o.html_from, e.what());
  }
  fs::create_directories(o.out);
  WriteFileAtomic(fs::path(o.out) / "coverage.html", page);
  fmt::print("wrote {}/coverage.html from {}\n", o.out, o.html_from);
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<int> Prefixes(int k) {
  std::vector<int> out;
  for (int p = 16; p < k; p *= 2) out.push_back(p);
  out.push_back(k);
  return out;
}

void RunCoverage(CoverageOptions o) {
  if (!o.html_from.empty()) return RebuildPage(o);
  if (harness::NeedsLibTorch(o.estimator.name))
    RequireLibTorch(fmt::format("--estimator {}", o.estimator.name));
  if (o.train.empty()) ThrowInputError("--train is required");
  if (o.test.empty()) ThrowInputError("--test is required");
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
  if (o.tests < 1 || o.tests > 100000)
    ThrowInputError("--tests must be in [1, 100000], got {}", o.tests);
  coverage::SamplingOptions sampling;
  sampling.dense_points = o.dense_points;
  sampling.query_points = o.query_points;
  sampling.screen_points = std::min(32, o.query_points);
  sampling.prefixes = Prefixes(o.references);
  sampling.floor_shapes = std::min(8, o.tests);
  if (o.dense_points > 1000000)
    ThrowInputError("--points must be at most 1000000, got {}", o.dense_points);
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
  const bool study = !o.estimator.name.empty();
  if (!o.axes.empty() && !study) ThrowInputError("--axis needs --estimator");
  if (o.no_accuracy && !study) ThrowInputError("--no-accuracy needs --estimator");
  if (o.eval_frames < 0) ThrowInputError("--eval-frames must be >= 0, got {}", o.eval_frames);
  coverage::BreakingOptions bopt = o.breaking;
  bopt.metric = o.metric;
  bopt.drop = o.drop;
  bopt.bootstrap = o.bootstrap;
  coverage::TrendOptions topt;
  topt.bootstrap = o.bootstrap;
  if (study) {
    bopt.Check();
    topt.Check();
    coverage::ReportedMetricIndex(o.metric);
    o.estimator.Check();
  }
  const scene::Suite train = scene::LoadSuite(o.train);
  const scene::Suite test = scene::LoadSuite(o.test);
  std::vector<coverage::BreakingAxis> breaking_axes;
  for (const std::string& name : o.axes) {
    for (const std::string& a :
         name == "all" ? coverage::SweepAxisNames(test) : std::vector<std::string>{name})
      for (coverage::BreakingAxis& b : coverage::BreakingAxesFor(train, test, a, o.tolerance))
        breaking_axes.push_back(std::move(b));
  }
  const uint64_t seed = o.seed >= 0 ? static_cast<uint64_t>(o.seed) : test.seed;
  CheckReplaceableOutput(o.out, "coverage.json");
  StagingDir staging(o.out);
  ThreadLimit limit(Globals().threads);

  const std::vector<shapes::ShapeInstance> train_meshes = coverage::ImportSuiteMeshes(train);
  const std::vector<shapes::ShapeInstance> test_meshes = coverage::ImportSuiteMeshes(test);
  harness::LoopOptions loop;
  loop.threads = Globals().threads;
  std::unique_ptr<PoseEstimator> estimator;
  if (study) {
    harness::EstimatorOptions eo = o.estimator;
    eo.threads = Globals().threads;
    estimator = harness::MakeEstimator(eo);
  }

  // Accuracy study: evaluate the test suite once, then sample every detected
  // object's own shape (compared with the references in the loop below).
  coverage::AccuracyRun acc;
  std::vector<eval::Record> records;
  std::vector<size_t> detected;                      // indices into records
  std::vector<coverage::ShapeSample> object_shapes;  // per detected record
  const bool accuracy = study && !o.no_accuracy;
  if (accuracy) {
    auto t0 = std::chrono::steady_clock::now();
    harness::LoopOptions lo = loop;
    lo.frames = o.eval_frames;
    records = harness::EvaluateSuite(test, *estimator, lo).records;
    acc.eval_s = Seconds(t0);
    std::vector<eval::Record> det;
    for (size_t i = 0; i < records.size(); ++i)
      if (records[i].has_prediction) {
        detected.push_back(i);
        det.push_back(records[i]);
      }
    t0 = std::chrono::steady_clock::now();
    object_shapes = coverage::RecordShapes(test, test_meshes, det, seed, sampling);
    acc.shapes_s = Seconds(t0);
    acc.estimator = o.estimator.name;
    acc.metric = o.metric;
    acc.records = static_cast<int>(records.size());
    acc.trend_options = topt;
    fmt::print(
        "accuracy: {} evaluated {} objects of {} ({} detected) in {:.1f} s; shapes sampled in "
        "{:.1f} s\n",
        o.estimator.name, records.size(), o.test, detected.size(), acc.eval_s, acc.shapes_s);
    std::fflush(stdout);
  }
  // Pools the per-category entries of one augmentation into "all".
  auto add_entry = [&](coverage::AccuracyEntry e) {
    e.trend = coverage::FitTrend(e.chamfer, e.pass, e.frame, topt);
    fmt::print(
        "accuracy: aug {:9s} {:7s} {} objects, pass {:.1f}%, slope per 0.01 CD {:.2f} [{:.2f}, "
        "{:.2f}]\n",
        e.aug, e.category, e.trend.n, 100.0 * e.trend.passes / std::max(1, e.trend.n),
        0.01 * e.trend.fit.slope, 0.01 * e.trend.slope_lo, 0.01 * e.trend.slope_hi);
    acc.entries.push_back(std::move(e));
  };

  coverage::CoverageRun run;
  run.train_suite = o.train;
  run.test_suite = o.test;
  run.seed = seed;
  run.references = o.references;
  run.tests_per_group = o.tests;
  run.sampling = sampling;
  double t_refs = 0, t_tests = 0, t_search = 0, t_examples = 0;
  for (const Category c : categories) {
    // Test shapes: every distinct distribution of the test cells.
    auto t0 = std::chrono::steady_clock::now();
    const std::vector<coverage::ShapeGroup> groups =
        coverage::TestShapeGroups(test, c, test_meshes);
    std::vector<std::vector<coverage::ShapeSample>> tests, floors;
    for (const coverage::ShapeGroup& g : groups) {
      tests.push_back(coverage::DrawShapes(g.distribution, c, seed, g.stream, o.tests, sampling));
      floors.push_back(coverage::DrawShapes(g.distribution, c, seed, g.stream,
                                            sampling.floor_shapes, sampling,
                                            coverage::kSecondSurfaceKey));
    }
    t_tests += Seconds(t0);
    for (const shapes::DeformMode aug : augs) {
      t0 = std::chrono::steady_clock::now();
      const std::vector<coverage::ShapeSample> refs =
          coverage::DrawShapes(coverage::TrainDistribution(train, aug, train_meshes), c, seed,
                               kReferenceStream, o.references, sampling);
      t_refs += Seconds(t0);
      if (accuracy) {
        t0 = std::chrono::steady_clock::now();
        coverage::AccuracyEntry e;
        e.aug = coverage::AugmentationName(aug);
        e.category = CategoryName(c);
        std::vector<size_t> mine;
        for (size_t k = 0; k < detected.size(); ++k)
          if (records[detected[k]].category == c) mine.push_back(k);
        for (const eval::Record& r : records) e.undetected += r.category == c && !r.has_prediction;
        std::vector<double> cd(mine.size());
        ParallelFor(size_t{0}, mine.size(), [&](size_t m) {
          cd[m] = coverage::NearestByChamfer(object_shapes[mine[m]], refs, sampling).chamfer;
        });
        for (size_t m = 0; m < mine.size(); ++m) {
          const eval::Record& r = records[detected[mine[m]]];
          e.chamfer.push_back(cd[m]);
          e.rotation_deg.push_back(r.errors.rotation_deg);
          e.translation_cm.push_back(r.errors.translation_cm);
          e.pass.push_back(coverage::Passes(r, o.metric));
          e.frame.push_back(r.frame);
        }
        acc.search_s += Seconds(t0);
        if (!e.chamfer.empty()) add_entry(std::move(e));
      }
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
        for (const double d : e.result.chamfer)
          mmd += d / static_cast<double>(e.result.chamfer.size());
        fmt::print("{:7s} aug {:9s} {:40s} MMD {:.4f}  floor {:.4f}  ({:.1f} s)\n", CategoryName(c),
                   e.aug, e.group_label, mmd, e.result.sampling_floor, dt);
        std::fflush(stdout);
        run.shapes.push_back(std::move(e));
      }
      // Example shapes under the last augmentation (the training suite's own
      // nonlinear one under --aug all): the worst-covered and the median test shape.
      if (o.examples && aug == augs.back()) {
        t0 = std::chrono::steady_clock::now();
        std::vector<std::tuple<double, size_t, int>> all;  // (CD, entry, test index)
        for (size_t i = run.shapes.size() - groups.size(); i < run.shapes.size(); ++i)
          for (size_t j = 0; j < run.shapes[i].result.chamfer.size(); ++j)
            all.emplace_back(run.shapes[i].result.chamfer[j], i, static_cast<int>(j));
        std::sort(all.begin(), all.end());
        if (!all.empty()) {
          const coverage::ShapeDistribution train_d =
              coverage::TrainDistribution(train, aug, train_meshes);
          for (const auto& [pick, why] :
               {std::pair{all.back(), "worst covered"}, std::pair{all[all.size() / 2], "median"}}) {
            const auto [cd, i, j] = pick;
            const coverage::ShapeEntry& e = run.shapes[i];
            const size_t g = i - (run.shapes.size() - groups.size());
            coverage::ExamplePair x;
            x.aug = e.aug;
            x.category = CategoryName(c);
            x.group_label = e.group_label;
            x.why = why;
            x.test_index = j;
            x.reference_index = e.result.nearest[static_cast<size_t>(j)];
            x.chamfer = cd;
            x.test_png = coverage::PngDataUri(coverage::RenderPreview(
                coverage::MakeShape(groups[g].distribution, c, seed, groups[g].stream, j).mesh));
            x.reference_png = coverage::PngDataUri(coverage::RenderPreview(
                coverage::MakeShape(train_d, c, seed, kReferenceStream, x.reference_index).mesh));
            run.examples.push_back(std::move(x));
          }
        }
        t_examples += Seconds(t0);
      }
    }
  }
  if (accuracy) {
    // Every category of each augmentation, pooled.
    const size_t per_category = acc.entries.size();
    for (const shapes::DeformMode aug : augs) {
      coverage::AccuracyEntry all;
      all.aug = coverage::AugmentationName(aug);
      all.category = "all";
      for (size_t i = 0; i < per_category; ++i) {
        const coverage::AccuracyEntry& e = acc.entries[i];
        if (e.aug != all.aug) continue;
        all.chamfer.insert(all.chamfer.end(), e.chamfer.begin(), e.chamfer.end());
        all.rotation_deg.insert(all.rotation_deg.end(), e.rotation_deg.begin(),
                                e.rotation_deg.end());
        all.translation_cm.insert(all.translation_cm.end(), e.translation_cm.begin(),
                                  e.translation_cm.end());
        all.pass.insert(all.pass.end(), e.pass.begin(), e.pass.end());
        all.frame.insert(all.frame.end(), e.frame.begin(), e.frame.end());
        all.undetected += e.undetected;
      }
      if (!all.chamfer.empty()) add_entry(std::move(all));
    }
    run.accuracy = std::move(acc);
  }

  // Breaking points: one search per axis (two for lid angles).
  std::vector<std::pair<std::string, double>> t_breaking;
  for (const coverage::BreakingAxis& axis : breaking_axes) {
    const auto t0 = std::chrono::steady_clock::now();
    auto evaluate = [&](double value, int batch) {
      const auto tb = std::chrono::steady_clock::now();
      const scene::Suite s = coverage::BreakingSuite(test, axis, value, batch, bopt.batch);
      std::vector<eval::Record> r = harness::EvaluateSuite(s, *estimator, loop).records;
      fmt::print("breaking {:26s} value {:<8.4g} batch {:2d}: {} objects ({:.1f} s)\n", axis.label,
                 value, batch, r.size(), Seconds(tb));
      std::fflush(stdout);
      return r;
    };
    coverage::BreakingPoint bp = coverage::FindBreakingPoint(axis, bopt, evaluate);
    const double dt = Seconds(t0);
    fmt::print(
        "breaking {:26s} baseline {:.1f} target {:.1f}: {} [{}, {}] after {} frames, {} rounds "
        "({}; {:.0f} s)\n",
        axis.label, bp.baseline.metric, bp.target,
        bp.found ? fmt::format("{:.4g}", bp.estimate) : "none", bp.lo, bp.hi, bp.frames,
        bp.rounds.size(), bp.stop, dt);
    std::fflush(stdout);
    t_breaking.emplace_back(axis.label, dt);
    run.breaking_points.push_back(std::move(bp));
  }
  run.estimator = o.estimator.name;
  for (const shapes::DeformMode aug : augs)
    run.conditions.push_back(
        {coverage::AugmentationName(aug), coverage::CompareConditions(train, test, aug)});
  run.timing_s = {{"reference_shapes", t_refs},
                  {"test_shapes", t_tests},
                  {"nearest_search", t_search},
                  {"examples", t_examples},
                  {"threads", Globals().threads}};
  if (run.accuracy)
    run.timing_s["accuracy"] = {{"eval", run.accuracy->eval_s},
                                {"object_shapes", run.accuracy->shapes_s},
                                {"nearest_search", run.accuracy->search_s}};
  for (const auto& [label, dt] : t_breaking) run.timing_s["breaking_points"][label] = dt;
  run.timing_s["total"] = Seconds(t_start);
  const nlohmann::json doc = coverage::CoverageJson(run);
  WriteFileAtomic(staging.staging() / "coverage.json", doc.dump(1) + "\n");
  WriteFileAtomic(staging.staging() / "coverage.html", coverage::CoverageHtml(doc));
  staging.Commit();
  int flagged = 0;
  for (const auto& a : run.conditions)
    for (const auto& f : a.factors) flagged += f.Flagged();
  fmt::print(
      "wrote {}/coverage.json and coverage.html ({} shape comparisons, {} flagged condition cells, "
      "{:.1f} s)\n",
      o.out, run.shapes.size(), flagged, Seconds(t_start));
}

}  // namespace

void AddCoverageCommand(CLI::App& app) {
  auto options = std::make_shared<CoverageOptions>();
  options->estimator.name
      .clear();  // EstimatorOptions defaults to the oracle; no study unless asked
  CLI::App* cmd = app.add_subcommand(
      "coverage", "How well a training augmentation covers a test suite's shapes and conditions");
  cmd->add_option("--train", options->train, "Training suite (YAML; required)");
  cmd->add_option("--test", options->test, "Test suite (YAML; required)");
  cmd->add_option("--aug", options->aug,
                  "Augmentation replacing the training suite's deformation type: none, linear, "
                  "nonlinear (A1; A2 for laptops) or all (each of the three)")
      ->capture_default_str();
  cmd->add_option("--out", options->out, "Output folder (replaced atomically)")->required();
  cmd->add_option("--references", options->references,
                  "K: training shapes per category and augmentation")
      ->capture_default_str();
  cmd->add_option("--tests", options->tests, "M: test shapes per category and test shape group")
      ->capture_default_str();
  cmd->add_option("--points", options->dense_points, "Surface samples per shape (the k-d tree)")
      ->capture_default_str();
  cmd->add_option("--queries", options->query_points, "Samples per shape used as Chamfer queries")
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "Seed (default: the test suite's)");
  cmd->add_option("--category", options->categories, "One category, or all")->capture_default_str();
  cmd->add_option(
      "--estimator", options->estimator.name,
      "Accuracy against coverage and breaking points with this estimator: oracle, icp or rbp:PATH");
  cmd->add_option("--priors", options->estimator.priors, "Shape priors folder (icp)")
      ->capture_default_str();
  cmd->add_option("--rbp-preset", options->estimator.rbp_preset,
                  "Network preset of an rbp:PATH checkpoint")
      ->capture_default_str();
  cmd->add_option("--eval-frames", options->eval_frames,
                  "Accuracy study: the first N test frames (0 = all)")
      ->capture_default_str();
  cmd->add_flag("--no-accuracy", options->no_accuracy, "With --estimator: breaking points only");
  cmd->add_option("--metric", options->metric,
                  "Metric of the accuracy study and the breaking points (10deg5cm, IoU50, ...)")
      ->capture_default_str();
  cmd->add_option("--drop", options->drop, "Breaking point: points below the in-range value")
      ->capture_default_str();
  cmd->add_option(
      "--axis", options->axes,
      "Breaking point on this sweep axis of the test suite (repeatable; all = every axis)");
  cmd->add_option("--tolerance", options->tolerance,
                  "Breaking point: stop when its interval is this share of the searched range wide")
      ->capture_default_str();
  cmd->add_option("--batch", options->breaking.batch, "Breaking point: frames added at a time")
      ->capture_default_str();
  cmd->add_option("--baseline-batches", options->breaking.baseline_batches,
                  "Breaking point: batches of the in-range baseline before the search")
      ->capture_default_str();
  cmd->add_option("--max-frames", options->breaking.max_frames,
                  "Breaking point: frame budget per axis")
      ->capture_default_str();
  cmd->add_option("--bootstrap", options->bootstrap,
                  "Bootstrap resamples (trend band, breaking-point intervals)")
      ->capture_default_str();
  cmd->add_flag("!--no-examples", options->examples, "Leave out the rendered example shapes");
  cmd->add_option("--html-from", options->html_from,
                  "Only rebuild coverage.html in --out from this coverage.json (no suites needed)");
  cmd->callback([options] { RunCoverage(*options); });
}

}  // namespace rbpsim::app
