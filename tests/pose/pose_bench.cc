// RBP-Pose latency and training-step cost (a benchmark, not a test):
//   build/tests/pose/pose_bench [--threads 2] [--iters 20] [--sweep] [--train-only]
//                               [--profile]
// Prints per-object inference latency at batch 1 and 8 for the paper and cpu
// presets (fast path, with the share of each stage, and the reference modules
// for comparison), and the forward+backward time of one training step at batch 32
// with the fused 3D-GCN layers (the trainer's) and the reference modules.
// --sweep also times the candidate cpu widths behind NetConfig::Cpu();
// --train-only skips inference; --profile prints, for each path, the ops that
// take the step's time (LibTorch's profiler, self time on the calling thread).

#include <ATen/Parallel.h>
#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <string>
#include <vector>

#include "pose/fast_inference.h"
#include "pose/posenet.h"

namespace {

using namespace rbpsim;
using namespace rbpsim::pose;
using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a) {
  return std::chrono::duration<double, std::milli>(Clock::now() - a).count();
}
// CPU time of the whole process (all threads), ms: robust to other processes
// competing for the cores, unlike wall time.
double CpuMs() { return 1000.0 * std::clock() / CLOCKS_PER_SEC; }

PoseNetInputs Inputs(const NetConfig& c, int B, bool prior) {
  PoseNetInputs in;
  in.points = torch::randn({B, c.num_points, 3}) * 0.05 + torch::tensor({0.0f, 0.0f, 0.8f});
  in.obj_id = torch::arange(B, torch::kLong) % 6;
  in.mean_shape = torch::full({B, 3}, 0.1f);
  std::vector<Rng> r;
  for (int b = 0; b < B; ++b) r.emplace_back(b);
  in.obs_subsets = MakePoolSubsets(c, c.num_points, PoolMode::kRandom, r);
  if (prior) {
    in.prior = torch::rand({B, c.prior_points, 3}) - 0.5;
    in.prior_subsets = MakePoolSubsets(c, c.prior_points, PoolMode::kRandom, r);
  }
  return in;
}

void Inference(const NetConfig& c, int B, int iters) {
  torch::manual_seed(0);
  PoseNet9D net(c);
  net->eval();
  FastPoseNet fast(net);
  const auto in = Inputs(c, B, false);
  torch::NoGradGuard no_grad;
  for (int i = 0; i < 2; ++i) fast.Infer(in.points, in.obj_id, in.mean_shape, in.obs_subsets);
  StageTimes times;
  auto t = Clock::now();
  double c0 = CpuMs();
  for (int i = 0; i < iters; ++i)
    fast.Infer(in.points, in.obj_id, in.mean_shape, in.obs_subsets, &times);
  const double fast_ms = Ms(t) / iters / B;
  const double fast_cpu = (CpuMs() - c0) / iters / B;
  // Reference modules (unfused, BN unfolded, full 1833-channel head inputs).
  const int ref_iters = std::max(1, iters / 4);
  net->Forward(in, ForwardOptions{});
  t = Clock::now();
  c0 = CpuMs();
  for (int i = 0; i < ref_iters; ++i) net->Forward(in, ForwardOptions{});
  const double ref_ms = Ms(t) / ref_iters / B;
  const double ref_cpu = (CpuMs() - c0) / ref_iters / B;
  std::printf("| %-6s | %d | %8.2f | %8.2f | %8.2f | %8.2f |", c.preset.c_str(), B, fast_ms,
              fast_cpu, ref_ms, ref_cpu);
  double total = 0;
  for (const auto& [k, v] : times.ms) total += v;
  for (const auto& [k, v] : times.ms) std::printf(" %s %.0f%%;", k.c_str(), 100 * v / total);
  std::printf("\n");
}

// One training step: forward with the prior (and face) branch, a stand-in loss
// touching every output a training stage uses, backward, Adam.
struct StepRunner {
  PoseNet9D net{nullptr};
  std::unique_ptr<torch::optim::Adam> opt;
  PoseNetInputs in;
  ForwardOptions o;
  StepRunner(const NetConfig& c, int B, bool face, bool reference) {
    torch::manual_seed(0);
    net = PoseNet9D(c);
    net->train();
    opt = std::make_unique<torch::optim::Adam>(net->parameters(), torch::optim::AdamOptions(1e-4));
    in = Inputs(c, B, true);
    o.prior_branch = true;
    o.face_branch = face;
    o.fused_grad = !reference;
  }
  void Step() {
    opt->zero_grad();
    const auto out = net->Forward(in, o);
    auto loss = out.p_green_R.abs().sum() + out.p_red_R.abs().sum() + out.f_green_R.sum() +
                out.f_red_R.sum() + out.Pred_T.abs().sum() + out.Pred_s.abs().sum() +
                out.nocs_pred.abs().mean() + out.deform_field.abs().mean();
    if (o.face_branch)
      loss =
          loss + out.face_shift.abs().mean() + out.recon.abs().mean() + out.point_mask_conf.mean();
    loss.backward();
    opt->step();
  }
};

double best_cpu = 0;  // CPU ms of the best training step, set by TrainStep

double TrainStep(const NetConfig& c, int B, bool face, int iters, bool reference = false) {
  StepRunner runner(c, B, face, reference);
  double best = 1e30;
  best_cpu = 1e30;
  for (int i = 0; i < iters + 1; ++i) {
    const auto t = Clock::now();
    const double c0 = CpuMs();
    runner.Step();
    if (i > 0) best = std::min(best, Ms(t));  // first step warms up allocations
    if (i > 0) best_cpu = std::min(best_cpu, CpuMs() - c0);
  }
  return best;
}

std::string ShapeKey(const std::vector<std::vector<int64_t>>& shapes) {
  std::string key;
  for (const auto& s : shapes) {
    if (s.empty()) continue;
    key += key.empty() ? "[" : " [";
    for (size_t i = 0; i < s.size(); ++i) key += (i ? "," : "") + std::to_string(s[i]);
    key += "]";
  }
  return key;
}

// Self time (inclusive minus nested ops) per op and input shapes over `steps`
// steps, from the legacy profiler's push/pop ranges on each thread. Backward
// nodes appear as "autograd::engine::evaluate_function: XBackward0" with the
// aten ops they run nested inside; the share of ops with a >= 4-d input (the
// 3D-GCN layers' [B, V, K, ...] gathers and products) is printed as "gcn-shaped".
void ProfileTrainStep(const NetConfig& c, int B, bool reference, int steps, int top) {
  namespace prof = torch::autograd::profiler;
  using torch::profiler::impl::ProfilerConfig;
  using torch::profiler::impl::ProfilerState;
  StepRunner runner(c, B, false, reference);
  runner.Step();  // warm-up
  prof::enableProfilerLegacy(ProfilerConfig(ProfilerState::CPU, /*report_input_shapes=*/true));
  const auto t = Clock::now();
  for (int i = 0; i < steps; ++i) runner.Step();
  const double wall_ms = Ms(t) / steps;
  const auto lists = prof::disableProfilerLegacy();
  std::map<std::string, double> self_us, node_us;
  double gcn_us = 0, total_us = 0;
  for (const auto& list : lists) {
    std::vector<std::pair<const prof::LegacyEvent*, double>> stack;  // open range, children us
    for (const auto& e : list) {
      if (e.kind() == prof::EventKind::PushRange) {
        stack.emplace_back(&e, 0.0);
      } else if (e.kind() == prof::EventKind::PopRange && !stack.empty()) {
        const auto [start, children] = stack.back();
        stack.pop_back();
        const double us = start->cpuElapsedUs(e);
        const std::string name = start->name();
        const auto shapes = start->shapes();
        const double self = us - children;
        self_us[name + " " + ShapeKey(shapes)] += self;
        total_us += self;
        if (std::any_of(shapes.begin(), shapes.end(), [](const auto& s) { return s.size() >= 4; }))
          gcn_us += self;
        if (name.rfind("autograd::engine::evaluate_function: ", 0) == 0)
          node_us[name.substr(37)] += us;
        if (!stack.empty()) stack.back().second += us;
      }
    }
  }
  std::vector<std::pair<double, std::string>> rows;
  for (const auto& [k, v] : self_us) rows.emplace_back(v, k);
  std::sort(rows.rbegin(), rows.rend());
  std::printf(
      "\n%s 3D-GCN, B=%d: %.0f ms/step wall under the profiler; profiled self time %.0f "
      "ms/step, of it ops with a >= 4-d input (gcn-shaped) %.0f%%\n| op [input shapes] "
      "| ms/step | share |\n|---|---|---|\n",
      reference ? "reference" : "fused", B, wall_ms, total_us / 1000 / steps,
      100 * gcn_us / total_us);
  for (int i = 0; i < top && i < static_cast<int>(rows.size()); ++i)
    std::printf("| %s | %.1f | %.1f%% |\n", rows[i].second.c_str(), rows[i].first / 1000 / steps,
                100 * rows[i].first / total_us);
  rows.clear();
  for (const auto& [k, v] : node_us) rows.emplace_back(v, k);
  std::sort(rows.rbegin(), rows.rend());
  std::printf("\nbackward nodes (inclusive):");
  for (int i = 0; i < 10 && i < static_cast<int>(rows.size()); ++i)
    std::printf(" %s %.1f ms;", rows[i].second.c_str(), rows[i].first / 1000 / steps);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, iters = 20;
  bool sweep = false, train_only = false, profile = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--threads") && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--iters") && i + 1 < argc)
      iters = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--sweep"))
      sweep = true;
    else if (!std::strcmp(argv[i], "--train-only"))
      train_only = true;
    else if (!std::strcmp(argv[i], "--profile"))
      profile = true;
  }
  torch::set_num_threads(threads);
  if (profile) {
    for (bool reference : {true, false}) ProfileTrainStep(NetConfig::Cpu(), 32, reference, 2, 25);
    return 0;
  }
  if (!train_only) {
    std::printf(
        "threads %d\n\n| preset | batch | fast wall ms/object | fast CPU ms/object | reference "
        "wall "
        "| "
        "reference CPU | fast-path share |\n|---|---|---|---|---|---|---|\n",
        threads);
    for (const auto& c : {NetConfig::Paper(), NetConfig::Cpu()}) {
      for (int B : {1, 8}) Inference(c, B, iters);
    }
  }
  std::printf(
      "\n| config | N | M | encoder | head | 3D-GCN | train step B=32, stage 1: wall / CPU ms | + "
      "face branch: wall / CPU ms |\n|---|---|---|---|---|---|---|---|\n");
  std::vector<NetConfig> configs = {NetConfig::Cpu()};
  if (sweep) {
    auto make = [](int n, std::array<int, 5> e, std::array<int, 3> h) {
      NetConfig c = NetConfig::Cpu();
      c.preset = "candidate";
      c.num_points = n;
      c.encoder = e;
      c.head = h;
      return c;
    };
    configs.push_back(make(256, {16, 16, 32, 32, 64}, {64, 32, 32}));
    configs.push_back(make(256, {32, 32, 64, 64, 128}, {128, 64, 64}));
    configs.push_back(make(512, {32, 32, 64, 64, 128}, {128, 64, 64}));
    configs.push_back(make(256, {64, 64, 128, 128, 256}, {256, 128, 128}));
  }
  for (const auto& c : configs) {
    for (bool reference : {true, false}) {
      const double s1 = TrainStep(c, 32, false, 2, reference);
      const double s1c = best_cpu;
      const double s2 = TrainStep(c, 32, true, 2, reference);
      const double s2c = best_cpu;
      std::printf("| %s | %d | %d | %d/%d/%d/%d/%d | %d/%d/%d | %s | %.0f / %.0f | %.0f / %.0f |\n",
                  c.preset.c_str(), c.num_points, c.prior_points, c.encoder[0], c.encoder[1],
                  c.encoder[2], c.encoder[3], c.encoder[4], c.head[0], c.head[1], c.head[2],
                  reference ? "reference" : "fused", s1, s1c, s2, s2c);
    }
  }
  return 0;
}
