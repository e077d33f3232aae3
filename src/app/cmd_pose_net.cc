// `rbpsim pose-net`: run the RBP-Pose network on one point cloud and print the
// raw outputs under the official names plus the final R, t, s as JSON, so a
// port can be compared with the official PyTorch code on the same weights.

#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>

#include "app/commands.h"
#include "core/category.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/rng.h"
#include "pose/point_io.h"
#include "pose/preprocess.h"
#include "pose/rbp_pose.h"

namespace rbpsim::app {
namespace {

struct PoseNetCommandOptions {
  std::string preset = "paper";
  std::string config;  ///< JSON NetConfig (top level or under "config"), overrides --preset
  std::string weights;
  std::string points;
  std::string category;
  std::string pool = "strided";
  uint64_t seed = 0;
  bool reference = false;
};

nlohmann::json Vec(const Vec3d& v) { return {v.x(), v.y(), v.z()}; }

void RunPoseNet(const PoseNetCommandOptions& o) {
  pose::RunnerOptions ro;
  ro.config = pose::NetConfig::FromPreset(o.preset);
  if (!o.config.empty()) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(ReadFile(o.config));
    } catch (const nlohmann::json::exception& e) {
      ThrowInputError("{}: bad JSON: {}", o.config, e.what());
    }
    ro.config =
        pose::NetConfig::FromJson((j.contains("config") ? j["config"] : j).dump(), o.config);
  }
  ro.weights = o.weights;
  ro.pool = pose::ParsePoolMode(o.pool);
  ro.seed = o.seed;
  ro.fast = !o.reference;
  const int threads = Globals().threads;
  ro.threads =
      threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const Category category = ParseCategory(o.category);
  Points3f cloud = pose::LoadPointCloud(o.points);
  const int n = ro.config.num_points;
  const int given = static_cast<int>(cloud.rows());
  if (given != n) {
    // As the official loader: a random N-subset, or all points plus draws with replacement.
    Rng rng = Rng::Derive(o.seed, {0x9e3779b9});
    cloud = pose::SamplePoints(cloud, n, rng);
  }
  pose::PoseNetRunner runner(ro);
  const pose::RawPoseOutput r = runner.Run({cloud}, {category}, {{0, 0}}).at(0);

  nlohmann::ordered_json j;
  j["preset"] = ro.config.preset;
  j["weights"] = o.weights;
  j["points"] = o.points;
  j["num_points"] = n;
  j["points_given"] = given;
  j["category"] = std::string(CategoryName(category));
  j["pool"] = o.pool;
  j["seed"] = o.seed;
  j["path"] = o.reference ? "reference" : "fast";
  j["p_green_R"] = Vec(r.p_green_R);
  j["p_red_R"] = Vec(r.p_red_R);
  j["f_green_R"] = r.f_green_R;
  j["f_red_R"] = r.f_red_R;
  j["Pred_T"] = Vec(r.Pred_T);
  j["Pred_s"] = Vec(r.Pred_s);
  const Mat3d& R = r.box.camera_from_object.R;
  j["R"] = {Vec(R.row(0).transpose()), Vec(R.row(1).transpose()), Vec(R.row(2).transpose())};
  j["t"] = Vec(r.box.camera_from_object.t);
  j["s"] = Vec(r.box.size);
  j["score"] = r.score;
  std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace

void AddPoseNetCommand(CLI::App& app) {
  auto o = std::make_shared<PoseNetCommandOptions>();
  CLI::App* cmd = app.add_subcommand("pose-net", kPoseNetSummary);
  cmd->add_option("--preset", o->preset, "Network preset: paper (official widths, N = 1028) or cpu")
      ->capture_default_str();
  cmd->add_option("--config", o->config,
                  "Network widths as JSON (e.g. a fixture's expected.json); overrides --preset");
  cmd->add_option("--weights", o->weights,
                  "Official .pth (torch.save state_dict) or rbpsim checkpoint")
      ->required();
  cmd->add_option("--points", o->points,
                  "Point cloud: text (x y z per line) or .npy {N,3}; metres, camera frame")
      ->required();
  cmd->add_option("--category", o->category, "bottle, bowl, camera, can, laptop, mug or 0-5")
      ->required();
  cmd->add_option("--pool", o->pool, "Pooling subset: strided (deterministic) or random (seeded)")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed for random pooling and point resampling")
      ->capture_default_str();
  cmd->add_flag("--reference", o->reference,
                "Use the reference (unfused) modules instead of the fast path");
  cmd->callback([o] { RunPoseNet(*o); });
}

}  // namespace rbpsim::app
