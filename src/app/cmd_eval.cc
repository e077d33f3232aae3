// `rbpsim eval`: run an estimator over a scene suite and write a report folder
// (records.jsonl, records.csv, metrics.json), replaced atomically.
//
// Every ground-truth object of every frame becomes one eval::Record: objects the
// detector missed or that kept no observed point are failures ("not detected"),
// so they lower recall exactly as a missed detection does in the official AP.

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>

#include "app/commands.h"
#include "baselines/icp.h"
#include "baselines/oracle.h"
#include "core/error.h"
#include "core/fs.h"
#include "report/html_report.h"
#include "report/metrics_json.h"
#include "report/records_io.h"
#include "scene/synthesis.h"
#include "shapes/priors.h"
#ifdef RBPSIM_HAVE_POSE
#include "pose/rbp_pose.h"
#endif
#ifdef RBPSIM_EVAL_DATA
#include "dataset/bop_reader.h"
#include "dataset/nocs_reader.h"
#endif

namespace rbpsim::app {
namespace {

using Clock = std::chrono::steady_clock;

struct EvalOptions {
  std::string suite = "scenes/robustness.yaml";
  std::string data;             ///< dataset folder (BOP or NOCS layout) instead of a suite
  std::string format = "auto";  ///< auto | bop | nocs
  std::string split = "test";
  std::string estimator = "oracle";
  std::string out = "reports/latest";
  int frames = 0;     ///< 0 = all
  int64_t seed = -1;  ///< -1 = the suite's
  std::string priors = "assets/priors";
  std::string rbp_preset = "cpu";  ///< network preset of an rbp:PATH checkpoint
  bool gt_masks = false;
  baselines::OracleOptions oracle;
  baselines::IcpOptions icp;
};

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// The commit of the source tree the binary runs in, or "unknown".
std::string Commit() {
  std::string out;
  if (FILE* pipe = popen("git rev-parse --short=12 HEAD 2>/dev/null", "r")) {
    char buffer[64];
    while (fgets(buffer, sizeof(buffer), pipe)) out += buffer;
    pclose(pipe);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out.empty() ? "unknown" : out;
}

std::unique_ptr<PoseEstimator> MakeEstimator(const EvalOptions& o) {
  if (o.estimator == "oracle") {
    baselines::OracleOptions oracle = o.oracle;
    return std::make_unique<baselines::OracleEstimator>(oracle);
  }
  if (o.estimator == "icp") {
    const shapes::ShapePriors priors = shapes::LoadPriors(o.priors);
    std::array<baselines::IcpCategoryModel, kNumCategories> models;
    for (Category c : kAllCategories)
      models[CategoryId(c)] = {priors[c].points, priors[c].mean_size};
    return std::make_unique<baselines::IcpEstimator>(models, o.icp);
  }
  if (o.estimator.rfind("rbp:", 0) == 0) {
#ifdef RBPSIM_HAVE_POSE
    pose::EstimatorOptions options;
    options.runner.config = pose::NetConfig::FromPreset(o.rbp_preset);
    options.runner.weights = o.estimator.substr(4);
    options.runner.threads = Globals().threads;
    if (options.runner.weights.empty())
      ThrowInputError("--estimator rbp:PATH: PATH (a checkpoint) is missing");
    return std::make_unique<pose::RbpPoseEstimator>(options);
#else
    ThrowInputError("--estimator {}: this binary was built without LibTorch (RBPSIM_WITH_TORCH=OFF)",
                    o.estimator);
#endif
  }
  ThrowInputError("--estimator {}: unknown (use oracle, icp or rbp:PATH)", o.estimator);
}

// Records of one frame: one per ground-truth object, in object order.
std::vector<eval::Record> EvaluateFrame(const scene::Observation& obs,
                                        const std::vector<ObjectSample>& samples,
                                        const std::vector<PoseEstimate>& estimates,
                                        const std::string& suite) {
  std::vector<eval::Record> records;
  for (const scene::ObjectTruth& t : obs.objects) {
    size_t k = 0;
    while (k < samples.size() && samples[k].instance != t.instance_id) ++k;
    if (k < samples.size()) {
      records.push_back(eval::MakeRecord(suite, samples[k], estimates[k]));
      continue;
    }
    ObjectSample missing;
    missing.frame = obs.frame;
    missing.instance = t.instance_id;
    missing.category = t.category;
    missing.gt = t.box;
    missing.handle_visible = t.handle_visible;
    missing.factors = obs.cell.factors;
    missing.factors["visib_fract"] =
        fmt::format("{}", std::round(t.stats.visib_fract * 1000) / 1000);
    PoseEstimate none;
    none.failure = "not detected (no mask or no valid depth)";
    records.push_back(eval::MakeRecord(suite, missing, none));
  }
  return records;
}

void WriteReport(const EvalOptions& o, const std::vector<eval::Record>& records,
                 report::RunInfo run);

#ifdef RBPSIM_EVAL_DATA
// Detects the layout of --data: a BOP split holds <scene>/scene_gt.json, a NOCS
// split <folder>/<im>_meta.txt; a `rbpsim render` output root holds bop/ or nocs/.
std::pair<std::string, fs::path> DataLayout(const EvalOptions& o) {
  const fs::path root = o.data;
  if (!fs::is_directory(root)) ThrowInputError("--data {}: not a folder", o.data);
  if (o.format == "bop" || o.format == "nocs") return {o.format, root};
  if (o.format != "auto") ThrowInputError("--format {}: unknown (use auto, bop, nocs)", o.format);
  auto layout_of = [&](const fs::path& dir) -> std::string {
    const fs::path split = dir / o.split;
    if (!fs::is_directory(split)) return "";
    for (const auto& entry : fs::directory_iterator(split)) {
      if (!entry.is_directory()) continue;
      if (fs::exists(entry.path() / "scene_gt.json")) return "bop";
      for (const auto& file : fs::directory_iterator(entry.path()))
        if (file.path().filename().string().size() == 13 &&
            file.path().filename().string().substr(4) == "_meta.txt")
          return "nocs";
    }
    return "";
  };
  for (const fs::path& dir : {root, root / "bop", root / "nocs"})
    if (const std::string layout = layout_of(dir); !layout.empty()) return {layout, dir};
  ThrowInputError(
      "--data {}: neither a BOP nor a NOCS-layout dataset (no {}/<scene>/scene_gt.json "
      "or {}/<folder>/<im>_meta.txt)",
      o.data, o.split, o.split);
}

// One record per ground-truth object of every image of a dataset.
void RunEvalData(const EvalOptions& o) {
  const auto t_start = Clock::now();
  const auto [layout, dir] = DataLayout(o);
  std::unique_ptr<PoseEstimator> estimator = MakeEstimator(o);
  CheckReplaceableOutput(o.out, "metrics.json");
  std::function<dataset::DatasetFrame(size_t)> read;
  std::vector<std::pair<std::string, int>> images;
  std::unique_ptr<dataset::BopReader> bop;
  std::unique_ptr<dataset::NocsReader> nocs;
  if (layout == "bop") {
    dataset::BopReaderOptions options;
    options.split = o.split;
    bop = std::make_unique<dataset::BopReader>(dir, options);
    images = bop->Images();
    read = [&](size_t i) { return bop->Read(images[i].first, images[i].second); };
  } else {
    dataset::NocsReaderOptions options;
    options.split = o.split;
    nocs = std::make_unique<dataset::NocsReader>(dir, options);
    images = nocs->Images();
    read = [&](size_t i) { return nocs->Read(images[i].first, images[i].second).frame; };
  }
  const size_t count = o.frames > 0 ? std::min<size_t>(o.frames, images.size()) : images.size();
  const std::string name = "data:" + fs::path(o.data).lexically_normal().filename().string();
  std::vector<eval::Record> records;
  double estimate_s = 0.0;
  for (size_t i = 0; i < count; ++i) {
    const dataset::DatasetFrame frame = read(i);
    std::vector<ObjectSample> samples = dataset::ToObjectSamples(frame, !o.gt_masks);
    for (ObjectSample& s : samples) s.frame = static_cast<int>(i);  // unique per image
    const auto t0 = Clock::now();
    const std::vector<PoseEstimate> estimates = estimator->Estimate(samples);
    estimate_s += Seconds(t0);
    for (const dataset::DatasetObject& object : frame.objects) {
      const std::string where = fmt::format("{}: {}/{} object {}", o.data, frame.scene,
                                            frame.image_id, object.instance_id);
      if (!object.category || !object.gt)
        ThrowInputError("{}: no category or ground-truth pose (not an rbpsim dataset?)", where);
      size_t k = 0;
      while (k < samples.size() && samples[k].instance != object.instance_id) ++k;
      if (k < samples.size()) {
        records.push_back(eval::MakeRecord(name, samples[k], estimates[k]));
        continue;
      }
      ObjectSample missing;
      missing.frame = static_cast<int>(i);
      missing.instance = object.instance_id;
      missing.category = *object.category;
      missing.gt = object.gt;
      missing.handle_visible = object.handle_visible;
      missing.factors = object.factors;
      PoseEstimate none;
      none.failure = "not detected (no mask or no valid depth)";
      records.push_back(eval::MakeRecord(name, missing, none));
    }
  }
  report::RunInfo run;
  run.suite = name;
  run.estimator = estimator->Name();
  run.num_frames = static_cast<int>(count);
  const double run_s = Seconds(t_start);
  run.timing = {{"estimate_s", estimate_s},
                {"run_wall_s", run_s},
                {"objects_per_s", records.size() / std::max(run_s, 1e-9)},
                {"threads", 1.0}};
  WriteReport(o, records, run);
}
#endif

void RunEval(const EvalOptions& o) {
  if (!o.data.empty()) {
#ifdef RBPSIM_EVAL_DATA
    return RunEvalData(o);
#else
    ThrowInputError("--data: this binary was built without the dataset module");
#endif
  }
  const auto t_start = Clock::now();
  if (o.frames < 0) ThrowInputError("--frames must be >= 0 (got {})", o.frames);
  o.oracle.Check();
  o.icp.Check();
  scene::Suite suite = scene::LoadSuite(o.suite);
  if (o.seed >= 0) suite.seed = static_cast<uint64_t>(o.seed);
  CheckReplaceableOutput(o.out, "metrics.json");
  std::unique_ptr<PoseEstimator> estimator = MakeEstimator(o);
  const scene::FrameSynthesizer synthesizer(suite);
  const int num_frames =
      o.frames > 0 ? std::min(o.frames, synthesizer.NumFrames()) : synthesizer.NumFrames();
  scene::SampleOptions sample_options;
  sample_options.use_detected_masks = !o.gt_masks;

  std::vector<std::vector<eval::Record>> per_frame(num_frames);
  std::atomic<int64_t> synth_ns{0}, estimate_ns{0}, objects{0};
  std::mutex estimator_mutex;  // estimators need not be thread-safe
  const int threads = Globals().threads > 0 ? Globals().threads : tbb::info::default_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(0, num_frames, [&](int frame) {
      const auto t0 = Clock::now();
      const scene::Observation obs = synthesizer.Synthesize(frame);
      const std::vector<ObjectSample> samples = scene::ExtractSamples(obs, sample_options);
      const auto t1 = Clock::now();
      std::vector<PoseEstimate> estimates;
      {
        std::lock_guard<std::mutex> lock(estimator_mutex);
        estimates = estimator->Estimate(samples);
      }
      const auto t2 = Clock::now();
      synth_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
      estimate_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(t2 - t1).count();
      objects += static_cast<int64_t>(obs.objects.size());
      per_frame[frame] = EvaluateFrame(obs, samples, estimates, suite.name);
    });
  });
  std::vector<eval::Record> records;
  for (auto& frame_records : per_frame)
    for (auto& r : frame_records) records.push_back(std::move(r));
  const double run_s = Seconds(t_start);

  report::RunInfo run;
  run.suite = suite.name;
  run.seed = suite.seed;
  run.estimator = estimator->Name();
  run.num_frames = num_frames;
  run.timing = {{"synthesize_s", synth_ns * 1e-9},
                {"estimate_s", estimate_ns * 1e-9},
                {"run_wall_s", run_s},
                {"objects_per_s", records.size() / std::max(run_s, 1e-9)},
                {"threads", static_cast<double>(threads)}};
  WriteReport(o, records, run);
}

void WriteReport(const EvalOptions& o, const std::vector<eval::Record>& records,
                 report::RunInfo run) {
  const auto t_report = Clock::now();
  const double run_s = run.timing["run_wall_s"];
  run.commit = Commit();
  StagingDir staging(o.out);
  report::WriteRecordsJsonl(staging.staging() / "records.jsonl", records);
  report::WriteRecordsCsv(staging.staging() / "records.csv", records);
  const eval::Summary summary = eval::Summarize(records);
  run.timing["summary_s"] = Seconds(t_report);
  report::WriteMetricsJson(staging.staging() / "metrics.json", records, run);
  // The page reads the files just written, so it shows exactly what they hold.
  report::WriteHtmlReport(staging.staging(), staging.staging() / "index.html");
  staging.Commit();

  const eval::Metrics& m = summary.mean;
  fmt::print("{} on {} ({} frames, seed {}): {} objects, {} failures, {:.1f} objects/s\n",
             run.estimator, run.suite, run.num_frames, run.seed, m.num_objects, m.num_failures,
             records.size() / std::max(run_s, 1e-9));
  fmt::print(
      "IoU25 {:.1f}  IoU50 {:.1f}  IoU75 {:.1f}  | true IoU25 {:.1f}  IoU50 {:.1f}  IoU75 {:.1f}\n",
      m.iou25, m.iou50, m.iou75, m.iou25_true, m.iou50_true, m.iou75_true);
  fmt::print("5deg2cm {:.1f}  5deg5cm {:.1f}  10deg2cm {:.1f}  10deg5cm {:.1f}  10deg10cm {:.1f}\n",
             m.deg5_cm2, m.deg5_cm5, m.deg10_cm2, m.deg10_cm5, m.deg10_cm10);
  fmt::print("rotation median {:.2f} deg, translation median {:.2f} cm; wrote {}\n",
             m.rotation_deg.median, m.translation_cm.median, o.out);
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "Run an estimator over a scene suite, write a report");
  cmd->add_option("--suite", o->suite, "Scene suite YAML")->capture_default_str();
  cmd->add_option("--data", o->data, "Dataset folder (BOP or NOCS layout) instead of --suite");
  cmd->add_option("--format", o->format, "--data layout: auto, bop, nocs")->capture_default_str();
  cmd->add_option("--split", o->split, "--data split folder")->capture_default_str();
  cmd->add_option("--estimator", o->estimator,
                  "oracle | icp | rbp:PATH (RBP-Pose checkpoint: rbpsim's own or the official .pth)")
      ->capture_default_str();
  cmd->add_option("--rbp-preset", o->rbp_preset, "rbp: network preset of the checkpoint (paper | cpu)")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Report folder (replaced atomically)")->capture_default_str();
  cmd->add_option("--frames", o->frames, "Evaluate the first N frames (0 = all)")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Override the suite's seed");
  cmd->add_option("--priors", o->priors, "Shape priors folder (icp)")->capture_default_str();
  cmd->add_flag("--gt-masks", o->gt_masks, "Use exact visible masks instead of detector masks");
  cmd->add_option("--oracle-rot-deg", o->oracle.rotation_noise_deg,
                  "oracle: rotation noise sigma (deg)")
      ->capture_default_str();
  cmd->add_option("--oracle-trans-m", o->oracle.translation_noise_m,
                  "oracle: translation noise sigma (m)")
      ->capture_default_str();
  cmd->add_option("--oracle-size-rel", o->oracle.size_noise_rel, "oracle: log-size noise sigma")
      ->capture_default_str();
  cmd->add_option("--oracle-fail", o->oracle.failure_rate, "oracle: simulated failure rate")
      ->capture_default_str();
  cmd->add_option("--oracle-seed", o->oracle.seed, "oracle: noise seed")->capture_default_str();
  cmd->add_option("--icp-min-points", o->icp.min_points, "icp: fewest points to fit")
      ->capture_default_str();
  cmd->add_option("--icp-visibility-weight", o->icp.visibility_weight,
                  "icp: weight of the model->observed term when ranking fits (0 = residual only)")
      ->capture_default_str();
  cmd->add_option("--icp-inliers", o->icp.inlier_fraction, "icp: fraction of correspondences kept")
      ->capture_default_str();
  cmd->callback([o] { RunEval(*o); });
}

}  // namespace rbpsim::app
