#include "pose/rbp_pose.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/category.h"
#include "core/error.h"
#include "pose/checkpoint.h"
#include "pose/fast_inference.h"
#include "pose/posenet.h"
#include "pose/preprocess.h"
#include "pose/rotation.h"

namespace rbpsim::pose {

void RunnerOptions::Check() const {
  config.Check();
  if (threads < 0) ThrowInputError("threads must be >= 0, got {}", threads);
}

void EstimatorOptions::Check() const {
  runner.Check();
  if (batch_size <= 0) ThrowInputError("batch_size must be positive, got {}", batch_size);
  if (min_points <= 0) ThrowInputError("min_points must be positive, got {}", min_points);
}

struct PoseNetRunner::Impl {
  RunnerOptions options;
  PoseNet9D net{nullptr};
  std::unique_ptr<FastPoseNet> fast;
};

PoseNetRunner::PoseNetRunner(const RunnerOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Check();
  impl_->options = options;
  if (options.threads > 0) torch::set_num_threads(options.threads);
  if (options.weights.empty()) {
    torch::manual_seed(options.init_seed);
    impl_->net = PoseNet9D(options.config);
    impl_->net->eval();
  } else {
    impl_->net = LoadWeights(options.weights, options.config);
  }
  if (options.fast) impl_->fast = std::make_unique<FastPoseNet>(impl_->net);
}

PoseNetRunner::~PoseNetRunner() = default;
PoseNetRunner::PoseNetRunner(PoseNetRunner&&) noexcept = default;
const RunnerOptions& PoseNetRunner::options() const { return impl_->options; }

int64_t PoseNetRunner::ParameterCount(bool inference_only) const {
  int64_t n = 0;
  for (const auto& p : impl_->net->named_parameters()) {
    const std::string& k = p.key();
    const bool inference =
        k.rfind("rot_", 0) == 0 || k.rfind("ts.", 0) == 0 || k.rfind("pcl_encoder_obs.", 0) == 0;
    if (!inference_only || inference) n += p.value().numel();
  }
  return n;
}

std::vector<RawPoseOutput> PoseNetRunner::Run(const std::vector<Points3f>& clouds,
                                              const std::vector<Category>& categories,
                                              const std::vector<std::pair<int, int>>& keys,
                                              std::map<std::string, double>* stage_ms) {
  RBPSIM_CHECK_EQ(clouds.size(), categories.size());
  RBPSIM_CHECK(keys.empty() || keys.size() == clouds.size());
  if (clouds.empty()) return {};
  const NetConfig& c = impl_->options.config;
  const int64_t B = static_cast<int64_t>(clouds.size());
  const int N = c.num_points;
  torch::NoGradGuard no_grad;
  const auto start = std::chrono::steady_clock::now();

  auto points = torch::empty({B, N, 3});
  auto obj_id = torch::empty({B}, torch::kLong);
  auto mean_shape = torch::empty({B, 3});
  std::vector<Rng> rngs;
  for (int64_t b = 0; b < B; ++b) {
    if (clouds[b].rows() != N) {
      ThrowInputError("point cloud {} has {} points, the {} network takes {}", b, clouds[b].rows(),
                      c.preset, N);
    }
    std::memcpy(points[b].data_ptr<float>(), clouds[b].data(), sizeof(float) * N * 3);
    obj_id[b] = CategoryId(categories[b]);
    const Vec3d ms = MeanSizeReal(categories[b]);
    for (int k = 0; k < 3; ++k) mean_shape[b][k] = static_cast<float>(ms[k]);
    const auto key = keys.empty() ? std::pair<int, int>{0, static_cast<int>(b)} : keys[b];
    rngs.push_back(Rng::Derive(impl_->options.seed, {static_cast<uint64_t>(key.first),
                                                     static_cast<uint64_t>(key.second)}));
  }
  const PoolSubsets subsets = MakePoolSubsets(c, N, impl_->options.pool, rngs);

  StageTimes times;
  PoseNetOutputs out;
  if (impl_->fast) {
    out = impl_->fast->Infer(points, obj_id, mean_shape, subsets, stage_ms ? &times : nullptr);
  } else {
    PoseNetInputs in;
    in.points = points;
    in.obj_id = obj_id;
    in.mean_shape = mean_shape;
    in.obs_subsets = subsets;
    out = impl_->net->Forward(in, ForwardOptions{});
  }
  const auto post = std::chrono::steady_clock::now();

  auto vec = [](const torch::Tensor& t, int64_t b) {
    const auto a = t.accessor<float, 2>();
    return Vec3d(a[b][0], a[b][1], a[b][2]);
  };
  std::vector<RawPoseOutput> result(B);
  for (int64_t b = 0; b < B; ++b) {
    RawPoseOutput& r = result[b];
    r.p_green_R = vec(out.p_green_R, b);
    r.p_red_R = vec(out.p_red_R, b);
    r.f_green_R = out.f_green_R[b].item<float>();
    r.f_red_R = out.f_red_R[b].item<float>();
    r.Pred_T = vec(out.Pred_T, b);
    r.Pred_s = vec(out.Pred_s, b);
    const bool sym = IsYSymmetric(categories[b]);
    const Mat3d R = RotationFromAxes(r.p_green_R, r.p_red_R, r.f_green_R, r.f_red_R, sym);
    r.box.camera_from_object.R = R;
    r.box.camera_from_object.t = r.Pred_T;
    r.box.size = r.Pred_s;
    r.score = sym ? r.f_green_R : std::sqrt(r.f_green_R * r.f_red_R);
  }
  if (stage_ms) {
    for (const auto& [k, v] : times.ms) (*stage_ms)[k] += v;
    const auto end = std::chrono::steady_clock::now();
    const double total = std::chrono::duration<double, std::milli>(post - start).count();
    double inside = 0;
    for (const auto& [k, v] : times.ms) inside += v;
    (*stage_ms)["input + pooling subsets"] += total - inside;
    (*stage_ms)["orthogonalisation + output"] +=
        std::chrono::duration<double, std::milli>(end - post).count();
  }
  return result;
}

namespace {

std::vector<Points3f> RandomClouds(int batch, int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Points3f> clouds(batch, Points3f(n, 3));
  for (auto& c : clouds) {
    for (int i = 0; i < n; ++i)
      c.row(i) << rng.Normal(0, 0.05), rng.Normal(0, 0.05), 0.8 + rng.Normal(0, 0.03);
  }
  return clouds;
}

}  // namespace

LatencyResult MeasureLatency(const RunnerOptions& options, int batch, int repeats) {
  PoseNetRunner runner(options);
  const auto clouds = RandomClouds(batch, options.config.num_points, 1);
  std::vector<Category> cats;
  for (int b = 0; b < batch; ++b) cats.push_back(kAllCategories[b % kNumCategories]);
  runner.Run(clouds, cats);  // warm-up
  std::vector<double> times;
  std::map<std::string, double> stages;
  for (int i = 0; i < repeats; ++i) {
    const auto t = std::chrono::steady_clock::now();
    runner.Run(clouds, cats, {}, &stages);
    times.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count());
  }
  std::sort(times.begin(), times.end());
  LatencyResult r;
  r.ms_per_object = times[times.size() / 2] / batch;
  double total = 0;
  for (const auto& [k, v] : stages) total += v;
  for (const auto& [k, v] : stages) r.stage_share[k] = total > 0 ? v / total : 0;
  return r;
}

double MeasureTrainStepMs(const NetConfig& config, int batch, bool face_branch, int repeats,
                          bool reference_gcn) {
  torch::manual_seed(0);
  PoseNet9D net(config);
  net->train();
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(1e-4));
  PoseNetInputs in;
  in.points =
      torch::randn({batch, config.num_points, 3}) * 0.05 + torch::tensor({0.0f, 0.0f, 0.8f});
  in.obj_id = torch::arange(batch, torch::kLong) % NetConfig::kNumCategories;
  in.mean_shape = torch::full({batch, 3}, 0.1f);
  in.prior = torch::rand({batch, config.prior_points, 3}) - 0.5;
  std::vector<Rng> rngs;
  for (int b = 0; b < batch; ++b) rngs.emplace_back(b);
  in.obs_subsets = MakePoolSubsets(config, config.num_points, PoolMode::kRandom, rngs);
  in.prior_subsets = MakePoolSubsets(config, config.prior_points, PoolMode::kRandom, rngs);
  ForwardOptions o;
  o.prior_branch = true;
  o.face_branch = face_branch;
  o.fused_grad = !reference_gcn;
  double best = 1e300;
  for (int i = 0; i <= repeats; ++i) {
    const auto t = std::chrono::steady_clock::now();
    opt.zero_grad();
    const auto out = net->Forward(in, o);
    auto loss = out.p_green_R.abs().sum() + out.p_red_R.abs().sum() + out.f_green_R.sum() +
                out.f_red_R.sum() + out.Pred_T.abs().sum() + out.Pred_s.abs().sum() +
                out.nocs_pred.abs().mean() + out.deform_field.abs().mean();
    if (face_branch)
      loss =
          loss + out.face_shift.abs().mean() + out.recon.abs().mean() + out.point_mask_conf.mean();
    loss.backward();
    opt.step();
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
    if (i > 0) best = std::min(best, ms);  // the first step warms up allocations
  }
  return best;
}

RbpPoseEstimator::RbpPoseEstimator(const EstimatorOptions& options)
    : options_(options), runner_((options.Check(), options.runner)) {}

RbpPoseEstimator::~RbpPoseEstimator() = default;

std::string RbpPoseEstimator::Name() const { return "rbp-pose-" + options_.runner.config.preset; }

std::vector<PoseEstimate> RbpPoseEstimator::Estimate(const std::vector<ObjectSample>& batch) {
  std::vector<PoseEstimate> result(batch.size());
  const int N = options_.runner.config.num_points;
  std::vector<size_t> todo;
  std::vector<Points3f> clouds;
  std::vector<Category> cats;
  std::vector<std::pair<int, int>> keys;
  auto flush = [&] {
    if (todo.empty()) return;
    const auto raw = runner_.Run(clouds, cats, keys);
    for (size_t k = 0; k < todo.size(); ++k) {
      PoseEstimate& e = result[todo[k]];
      e.ok = raw[k].box.camera_from_object.IsFinite() && raw[k].box.size.allFinite();
      if (!e.ok) e.failure = "non-finite network output";
      e.box = raw[k].box;
      e.score = raw[k].score;
    }
    todo.clear();
    clouds.clear();
    cats.clear();
    keys.clear();
  };
  for (size_t i = 0; i < batch.size(); ++i) {
    const ObjectSample& s = batch[i];
    const int count = static_cast<int>(s.points.rows());
    if (count < options_.min_points) {
      result[i].failure = fmt::format("too few points ({} < {})", count, options_.min_points);
      continue;
    }
    if (count == N) {
      clouds.push_back(s.points);
    } else {
      // A stream of its own, so the draw does not depend on the batch.
      Rng rng = Rng::Derive(options_.runner.seed, {0x5a3d1e, static_cast<uint64_t>(s.frame),
                                                   static_cast<uint64_t>(s.instance)});
      clouds.push_back(SamplePoints(s.points, N, rng));
    }
    todo.push_back(i);
    cats.push_back(s.category);
    keys.emplace_back(s.frame, s.instance);
    if (static_cast<int>(todo.size()) == options_.batch_size) flush();
  }
  flush();
  return result;
}

}  // namespace rbpsim::pose
