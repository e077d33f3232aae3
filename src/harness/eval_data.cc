// EvaluateDataset and DetectDataLayout: the dataset source of the loop
// (built when the dataset module is; eval_data_stub.cc otherwise).

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <memory>

#include "core/error.h"
#include "dataset/bop_reader.h"
#include "dataset/nocs_reader.h"
#include "harness/eval_loop.h"
#include "harness/frame_loop.h"

namespace rbpsim::harness {
namespace {

using internal::Clock;
using internal::Seconds;

// The split's layout under `dir`, or "" when it holds neither.
std::string LayoutOf(const fs::path& dir, const std::string& split) {
  const fs::path split_dir = dir / split;
  if (!fs::is_directory(split_dir)) return "";
  for (const auto& entry : fs::directory_iterator(split_dir)) {
    if (!entry.is_directory()) continue;
    if (fs::exists(entry.path() / "scene_gt.json")) return "bop";
    for (const auto& file : fs::directory_iterator(entry.path())) {
      const std::string name = file.path().filename().string();
      if (name.size() == 13 && name.substr(4) == "_meta.txt") return "nocs";
    }
  }
  return "";
}

}  // namespace

DatasetLayout DetectDataLayout(const std::string& data, const std::string& format,
                               const std::string& split) {
  const fs::path root = data;
  if (!fs::is_directory(root)) ThrowInputError("--data {}: not a folder", data);
  if (format == "bop" || format == "nocs") return {data, format, root, split};
  if (format != "auto") ThrowInputError("--format {}: unknown (use auto, bop, nocs)", format);
  for (const fs::path& dir : {root, root / "bop", root / "nocs"})
    if (const std::string layout = LayoutOf(dir, split); !layout.empty())
      return {data, layout, dir, split};
  ThrowInputError(
      "--data {}: neither a BOP nor a NOCS-layout dataset (no {}/<scene>/scene_gt.json "
      "or {}/<folder>/<im>_meta.txt)",
      data, split, split);
}

EvalRun EvaluateDataset(const DatasetLayout& layout, PoseEstimator& estimator,
                        const LoopOptions& options) {
  options.Check();
  const auto t_start = Clock::now();
  // Both readers' Read() are const and keep no state, so frames read in parallel.
  std::function<dataset::DatasetFrame(size_t)> read;
  std::vector<std::pair<std::string, int>> images;
  std::unique_ptr<dataset::BopReader> bop;
  std::unique_ptr<dataset::NocsReader> nocs;
  if (layout.layout == "bop") {
    dataset::BopReaderOptions reader_options;
    reader_options.split = layout.split;
    bop = std::make_unique<dataset::BopReader>(layout.dir, reader_options);
    images = bop->Images();
    read = [&](size_t i) { return bop->Read(images[i].first, images[i].second); };
  } else {
    dataset::NocsReaderOptions reader_options;
    reader_options.split = layout.split;
    nocs = std::make_unique<dataset::NocsReader>(layout.dir, reader_options);
    images = nocs->Images();
    read = [&](size_t i) { return nocs->Read(images[i].first, images[i].second).frame; };
  }
  const int count = static_cast<int>(
      options.frames > 0 ? std::min<size_t>(options.frames, images.size()) : images.size());
  const std::string name = "data:" + fs::path(layout.name).lexically_normal().filename().string();

  const std::vector<int> frames = options.shard.Frames(count);

  std::atomic<int64_t> read_ns{0};
  double estimate_s = 0.0;
  EvalRun run;
  run.records = internal::RunFrames(
      static_cast<int>(frames.size()), options.threads, estimator, estimate_s, options.progress,
      [&](int j, const internal::EstimateFn& estimate) {
        const int i = frames[j];  // the image's index in the whole dataset, whatever the shard
        const auto t0 = Clock::now();
        const dataset::DatasetFrame frame = read(i);
        std::vector<ObjectSample> samples = dataset::ToObjectSamples(frame, !options.gt_masks);
        for (ObjectSample& s : samples) s.frame = i;  // unique per image
        read_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
        const std::vector<PoseEstimate> estimates = estimate(samples);
        std::vector<eval::Record> records;
        for (const dataset::DatasetObject& object : frame.objects) {
          if (!object.category || !object.gt)
            ThrowInputError(
                "{}: {}/{} object {}: no category or ground-truth pose (not an rbpsim "
                "dataset?)",
                layout.name, frame.scene, frame.image_id, object.instance_id);
          size_t k = 0;
          while (k < samples.size() && samples[k].instance != object.instance_id) ++k;
          if (k < samples.size()) {
            records.push_back(eval::MakeRecord(name, samples[k], estimates[k]));
            continue;
          }
          ObjectSample missing;
          missing.frame = i;
          missing.instance = object.instance_id;
          missing.category = *object.category;
          missing.gt = object.gt;
          missing.handle_visible = object.handle_visible;
          missing.factors = object.factors;
          records.push_back(internal::NotDetected(name, std::move(missing)));
        }
        return records;
      });
  const double run_s = Seconds(t_start);
  internal::FinishRun(name, estimator, static_cast<int>(frames.size()), count, options, "read_s",
                      read_ns * 1e-9, estimate_s, run_s, run);
  return run;
}

}  // namespace rbpsim::harness
