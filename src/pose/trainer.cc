#include "pose/trainer.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/log.h"
#include "core/train_log.h"
#include "pose/checkpoint.h"
#include "pose/losses.h"
#include "pose/posenet.h"
#include "pose/ranger.h"
#include "pose/rotation.h"

namespace rbpsim::pose {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

constexpr double kPi = 3.14159265358979323846;
// Rng::Derive streams of step s: Derive(seed, {s, b, kStream...}).
constexpr uint64_t kAugmentStream = 1, kResampleStream = 2, kPoolStream = 3, kModelStream = 4,
                   kTorchStream = 5;
constexpr float kNocsMargin = 0.02f;  // a point is the object's when its NOCS is in [-m, 1+m]^3

struct Batch {
  int64_t step = 0;          // 1-based step this batch is for
  std::string source_state;  // source State() right after this batch was drawn
  double produce_s = 0;      // seconds spent producing it
  int produced = 0;          // samples drawn from the source (incl. rejected)
  PoseNetInputs in;
  LossTargets gt;
  std::vector<Category> categories;
};

bool YSym(const ObjectSample& o) {
  return IsYSymmetric(o.category) || (o.category == Category::kMug && !o.handle_visible);
}

int ValidPoints(const ObjectSample& o) {
  if (o.nocs.rows() == 0) return static_cast<int>(o.points.rows());
  int n = 0;
  for (Eigen::Index i = 0; i < o.nocs.rows(); ++i) {
    n += (o.nocs.row(i).array() >= -kNocsMargin).all() &&
         (o.nocs.row(i).array() <= 1 + kNocsMargin).all();
  }
  return n;
}

torch::Tensor FromPoints(const Points3f& p) {
  return torch::from_blob(const_cast<float*>(p.data()), {p.rows(), 3}, torch::kFloat).clone();
}

LossOptions MakeLossOptions(const TrainOptions& o) {
  LossOptions l;
  l.lambda_pose = o.loss.lambda_pose;
  l.lambda_shape = o.loss.lambda_shape;
  l.lambda_sprv = o.loss.lambda_sprv;
  l.lambda_con = o.loss.lambda_con;
  l.lambda0 = o.loss.lambda0;
  l.face = ParseFaceMode(o.loss.face);
  l.consistency = o.loss.consistency;
  l.shape_losses = o.loss.shape_losses;
  l.Check();
  return l;
}

}  // namespace

void TrainOptions::Check() const {
  if (stage != 1 && stage != 2) ThrowInputError("--stage must be 1 or 2, got {}", stage);
  if (iters < 1) ThrowInputError("--iters must be >= 1, got {}", iters);
  if (batch_size < 2) ThrowInputError("batch size must be >= 2 (BatchNorm), got {}", batch_size);
  if (checkpoint_every < 1 || val_every < 1 || log_every < 1)
    ThrowInputError("checkpoint/val/log periods must be >= 1");
  if (warmup_iters < 0 || !(warmup_factor > 0 && warmup_factor <= 1))
    ThrowInputError("bad warm-up settings");
  if (!(anneal_point >= 0 && anneal_point <= 1)) ThrowInputError("anneal_point must be in [0, 1]");
  if (!(grad_clip > 0)) ThrowInputError("grad_clip must be > 0");
  if (model_points < 1 || min_valid_points < 1)
    ThrowInputError("model_points and min_valid_points must be >= 1");
  if (threads < 0) ThrowInputError("--threads must be >= 0");
  if (loss.predict_uncertainty && loss.face == "none")
    ThrowInputError("--predict-uncertainty needs the face branch (stage 2 or --face dvpb|sprv)");
  net.Check();
  augment.Check();
  MakeLossOptions(*this);
  RangerOptions r{lr, alpha, lookahead_k, 5.0, beta1, beta2, eps, 0.0, true};
  r.Check();
}

std::string TrainOptions::ToJson() const {
  nlohmann::ordered_json j;
  j["stage"] = stage;
  j["iters"] = iters;
  j["batch_size"] = batch_size;
  j["seed"] = seed;
  j["net"] = nlohmann::json::parse(net.ToJson());
  j["pool"] = PoolModeName(pool);
  j["loss"] = {{"lambda", {loss.lambda_pose, loss.lambda_shape, loss.lambda_sprv, loss.lambda_con}},
               {"lambda0", loss.lambda0},
               {"face", loss.face},
               {"consistency", loss.consistency},
               {"shape_losses", loss.shape_losses},
               {"predict_uncertainty", loss.predict_uncertainty}};
  j["augment"] = {
      {"p",
       {augment.p_scale, augment.p_rigid, augment.p_box_cage, augment.p_noise, augment.p_shape}},
      {"shape", augment.shape == shapes::DeformMode::kNone     ? "none"
                : augment.shape == shapes::DeformMode::kLinear ? "linear"
                                                               : "nonlinear"}};
  j["ranger"] = {
      {"lr", lr}, {"alpha", alpha}, {"k", lookahead_k}, {"betas", {beta1, beta2}}, {"eps", eps}};
  j["schedule"] = {{"warmup_iters", warmup_iters},
                   {"warmup_factor", warmup_factor},
                   {"anneal_point", anneal_point}};
  j["grad_clip"] = grad_clip;
  j["min_valid_points"] = min_valid_points;
  j["model_points"] = model_points;
  j["threads"] = threads;
  j["init_weights"] = init_weights;
  return j.dump(2);
}

struct Trainer::Impl {
  TrainOptions opt;
  LossOptions loss;
  std::vector<CategoryPriorData> priors;
  SampleSource* source = nullptr;
  std::vector<TrainSample> validation;
  PoseNet9D net{nullptr};
  std::unique_ptr<Ranger> ranger;
  std::vector<torch::Tensor> params;
  int64_t iter = 0;          // steps done
  std::string source_state;  // source position after the last consumed batch
  std::vector<std::string> csv_terms;
  double produce_s = 0;
  int64_t produced = 0;

  // The shape priors the network sees, {6, M, 3}: stored in checkpoint.pt so
  // that a resume with other priors (assets/priors rebuilt since the run
  // started) is refused instead of silently continuing on other inputs.
  torch::Tensor PriorTensor() const {
    std::vector<torch::Tensor> rows;
    for (const auto& p : priors) rows.push_back(FromPoints(p.points));
    return torch::stack(rows);
  }

  // Tensors of a list of samples, already augmented and resampled.
  void Tensorize(std::vector<TrainSample>& samples, int64_t step, PoolMode pool,
                 Batch* batch) const {
    const NetConfig& c = opt.net;
    const int64_t B = static_cast<int64_t>(samples.size()), N = c.num_points, M = c.prior_points,
                  Mm = opt.model_points;
    auto points = torch::empty({B, N, 3}), nocs = torch::zeros({B, N, 3}),
         mask = torch::ones({B, N});
    auto R = torch::empty({B, 3, 3}), t = torch::empty({B, 3}), size = torch::empty({B, 3}),
         mean_shape = torch::empty({B, 3}), prior = torch::empty({B, M, 3}),
         model = torch::zeros({B, Mm, 3}), has_model = torch::zeros({B}), y_sym = torch::zeros({B});
    auto obj_id = torch::empty({B}, torch::kLong);
    std::vector<Rng> pool_rngs;
    batch->categories.clear();
    for (int64_t b = 0; b < B; ++b) {
      const ObjectSample& o = samples[b].object;
      const Box9D& box = *o.gt;
      RBPSIM_CHECK_EQ(o.points.rows(), N);
      points[b].copy_(FromPoints(o.points));
      if (o.nocs.rows() == N) {
        auto n = FromPoints(o.nocs);
        nocs[b].copy_(n - 0.5);
        mask[b].copy_(((n >= -kNocsMargin) & (n <= 1 + kNocsMargin)).all(1).to(torch::kFloat));
      }
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) R[b][i][j] = static_cast<float>(box.camera_from_object.R(i, j));
        t[b][i] = static_cast<float>(box.camera_from_object.t[i]);
        size[b][i] = static_cast<float>(box.size[i]);
        mean_shape[b][i] = static_cast<float>(MeanSizeReal(o.category)[i]);
      }
      const Points3f& pr = priors[CategoryId(o.category)].points;
      RBPSIM_CHECK_EQ(pr.rows(), M);
      prior[b].copy_(FromPoints(pr));
      const Points3f& mp = samples[b].model;
      if (mp.rows() > 0) {
        Rng rng = Rng::Derive(
            opt.seed, {static_cast<uint64_t>(step), static_cast<uint64_t>(b), kModelStream});
        Points3f pick(Mm, 3);
        for (int64_t i = 0; i < Mm; ++i)
          pick.row(i) =
              mp.row(mp.rows() >= Mm ? i * mp.rows() / Mm : rng.UniformInt(0, mp.rows() - 1));
        model[b].copy_(FromPoints(pick));
        has_model[b] = 1.0f;
      }
      y_sym[b] = YSym(o) ? 1.0f : 0.0f;
      obj_id[b] = CategoryId(o.category);
      batch->categories.push_back(o.category);
      pool_rngs.push_back(Rng::Derive(
          opt.seed, {static_cast<uint64_t>(step), static_cast<uint64_t>(b), kPoolStream}));
    }
    batch->in.points = points;
    batch->in.obj_id = obj_id;
    batch->in.mean_shape = mean_shape;
    batch->in.prior = prior;
    batch->in.obs_subsets = MakePoolSubsets(c, static_cast<int>(N), pool, pool_rngs);
    auto prior_rngs = pool_rngs;
    for (auto& r : prior_rngs) r.NextU64();
    batch->in.prior_subsets = MakePoolSubsets(c, static_cast<int>(M), pool, prior_rngs);
    batch->gt =
        LossTargets{points, R, t, size, mean_shape, nocs, mask, model, has_model, y_sym, obj_id};
  }

  // Batch for 1-based step `step`: draws from the source until batch_size
  // usable samples are found, augments and resamples each.
  Batch MakeBatch(int64_t step) {
    const auto start = Clock::now();
    Batch batch;
    batch.step = step;
    std::vector<TrainSample> samples;
    int guard = 0;
    while (static_cast<int>(samples.size()) < opt.batch_size) {
      auto more = source->Next(opt.batch_size - static_cast<int>(samples.size()));
      batch.produced += static_cast<int>(more.size());
      for (auto& s : more) {
        if (!s.object.gt || s.object.points.rows() == 0) continue;
        if (ValidPoints(s.object) < opt.min_valid_points) continue;
        samples.push_back(std::move(s));
      }
      if (++guard > 1000)
        ThrowInputError("{}: no usable training samples (too few object points)",
                        source->Describe());
    }
    for (size_t b = 0; b < samples.size(); ++b) {
      Rng aug = Rng::Derive(opt.seed, {static_cast<uint64_t>(step), b, kAugmentStream});
      Augment(opt.augment, &samples[b], aug);
      Rng rs = Rng::Derive(opt.seed, {static_cast<uint64_t>(step), b, kResampleStream});
      ResamplePoints(&samples[b], opt.net.num_points, rs);
    }
    batch.source_state = source->State();
    Tensorize(samples, step, opt.pool, &batch);
    batch.produce_s = Seconds(start, Clock::now());
    return batch;
  }

  double Lr(int64_t it) const { return opt.lr * LrFactor(opt, it); }

  StepRecord TrainStep(Batch& batch) {
    StepRecord rec;
    rec.iter = batch.step;
    rec.lr = Lr(batch.step - 1);
    const auto start = Clock::now();
    torch::manual_seed(
        Rng::Derive(opt.seed, {static_cast<uint64_t>(batch.step), kTorchStream}).NextU64());
    net->train();
    ForwardOptions fo;
    fo.prior_branch = loss.shape_losses;
    fo.face_branch = loss.face != FaceMode::kNone;
    fo.face_hypotheses = loss.face == FaceMode::kSprv;
    fo.predict_uncertainty = opt.loss.predict_uncertainty;
    fo.fused_grad = !opt.reference_gcn;
    const PoseNetOutputs out = net->Forward(batch.in, fo);
    const LossTerms terms = ComputeLosses(out, batch.gt, batch.in.prior, loss);
    ranger->ZeroGrad();
    const auto fwd_end = Clock::now();
    rec.forward_s = Seconds(start, fwd_end);
    rec.total = terms.total.item<double>();
    for (const auto& [name, v] : terms.terms) rec.terms.emplace_back(name, v.item<double>());
    if (std::isfinite(rec.total)) {
      terms.total.backward();
      const auto bwd_end = Clock::now();
      rec.backward_s = Seconds(fwd_end, bwd_end);
      rec.grad_norm = torch::nn::utils::clip_grad_norm_(params, opt.grad_clip);
      if (std::isfinite(rec.grad_norm)) {
        ranger->Step(rec.lr);
        rec.optim_s = Seconds(bwd_end, Clock::now());
      } else {
        rec.skipped = true;
      }
    } else {
      rec.skipped = true;
    }
    ranger->ZeroGrad();
    rec.step_s = Seconds(start, Clock::now());
    return rec;
  }

  void SaveState(const fs::path& dir) {
    torch::serialize::OutputArchive ar;
    for (const auto& [k, v] : NamedState(net)) ar.write("net." + k, v);
    torch::serialize::OutputArchive optim;
    ranger->Save(optim);
    ar.write("optim", optim);
    ar.write("priors", PriorTensor());
    nlohmann::ordered_json meta;
    meta["iter"] = iter;
    meta["source_state"] = source_state;
    meta["options"] = nlohmann::json::parse(opt.ToJson());
    const std::string m = meta.dump();
    ar.write("meta", torch::from_blob(const_cast<char*>(m.data()), {static_cast<int64_t>(m.size())},
                                      torch::kUInt8)
                         .clone());
    std::ostringstream ss;
    ar.save_to(ss);
    WriteFileAtomic(dir / "checkpoint.pt", ss.str());
    SaveCheckpoint(net,
                   {{"stage", std::to_string(opt.stage)},
                    {"iter", std::to_string(iter)},
                    {"source", source->Describe()}},
                   (dir / "model.ckpt").string());
  }

  void LoadState(const fs::path& path) {
    const std::string where = path.string();
    if (!fs::exists(path)) ThrowInputError("{}: no checkpoint to resume from", where);
    torch::serialize::InputArchive ar;
    try {
      ar.load_from(where);
    } catch (const c10::Error& e) {
      ThrowInputError("{}: not a training checkpoint: {}", where, e.what_without_backtrace());
    }
    torch::Tensor meta_t;
    if (!ar.try_read("meta", meta_t))
      ThrowInputError("{}: training checkpoint lacks its metadata", where);
    nlohmann::json meta;
    try {
      meta = nlohmann::json::parse(
          std::string(static_cast<const char*>(meta_t.data_ptr()), meta_t.numel()));
      const auto want = nlohmann::json::parse(opt.ToJson());
      if (meta.at("options") != want) {
        ThrowInputError("{}: the run was started with other options:\n{}\nvs now:\n{}", where,
                        meta.at("options").dump(2), want.dump(2));
      }
      iter = meta.at("iter").get<int64_t>();
      source_state = meta.at("source_state").get<std::string>();
    } catch (const nlohmann::json::exception& e) {
      ThrowInputError("{}: bad checkpoint metadata: {}", where, e.what());
    }
    // The priors are an input of every step but no option: a run resumed
    // with other priors cannot continue bit-exactly.
    torch::Tensor saved_priors;
    if (ar.try_read("priors", saved_priors)) {
      const torch::Tensor now = PriorTensor();
      if (saved_priors.sizes() != now.sizes() || !torch::equal(saved_priors, now)) {
        ThrowInputError(
            "{}: the shape priors differ from those the run was started with (max |diff| {:.3g}; "
            "assets/priors rebuilt since?): pass the original --priors, or start a new run",
            where,
            saved_priors.sizes() == now.sizes() ? (saved_priors - now).abs().max().item<double>()
                                                : std::nan(""));
      }
    } else {
      spdlog::warn(
          "{}: checkpoint predates stored shape priors; cannot check that --priors "
          "matches the run's (a mismatch breaks bit-exact resume)",
          where);
    }
    torch::NoGradGuard no_grad;
    for (auto& [k, v] : NamedState(net)) {
      torch::Tensor t;
      if (!ar.try_read("net." + k, t))
        ThrowInputError("{}: checkpoint lacks tensor \"{}\"", where, k);
      if (t.sizes() != v.sizes())
        ThrowInputError("{}: tensor \"{}\" has the wrong shape", where, k);
      v.copy_(t);
    }
    torch::serialize::InputArchive optim;
    if (!ar.try_read("optim", optim))
      ThrowInputError("{}: checkpoint lacks the optimizer state", where);
    ranger->Load(optim, where);
    source->Restore(source_state);
  }

  void InitFrom(const std::string& path) {
    Checkpoint ck = LoadCheckpoint(path);
    if (!(ck.net->config == opt.net))
      ThrowInputError("{}: network config differs from --preset", path);
    auto src = NamedState(ck.net);
    torch::NoGradGuard no_grad;
    // As the released stage 2 (resume_prior_only): everything but the face branch.
    for (auto& [k, v] : NamedState(net)) {
      if (k.rfind("face_recon.", 0) == 0) continue;
      v.copy_(src.at(k));
    }
  }
  // A fresh run's folder (it may hold other files, not a run's) gets
  // options.json; a resumed one is loaded from its checkpoint.pt and its
  // log.csv cut back to the checkpoint's step.
  void OpenRunFolder(const fs::path& dir, bool resume) {
    if (resume) {
      LoadState(dir / "checkpoint.pt");
      TruncateLog(dir / "log.csv");
    } else {
      // Other files (a redirected stdout.log) may be there; a run's own may not.
      for (const char* name : {"checkpoint.pt", "model.ckpt", "log.csv", "options.json"}) {
        if (fs::exists(dir / name)) {
          ThrowInputError(
              "{}: holds a training run ({}); use --resume to continue it, or another --out",
              dir.string(), name);
        }
      }
      fs::create_directories(dir);
      WriteFileAtomic(dir / "options.json", opt.ToJson() + "\n");
    }
    if (!fs::exists(dir / "options.json"))
      WriteFileAtomic(dir / "options.json", opt.ToJson() + "\n");
  }

  // Drops the log rows written after the checkpoint (a run killed between
  // them) and takes the loss-term columns from the header.
  void TruncateLog(const fs::path& csv) {
    if (!fs::exists(csv)) return;
    std::istringstream in(ReadFile(csv));
    std::string line, kept;
    bool header = true;
    while (std::getline(in, line)) {
      if (header) {
        kept += line + "\n";
        header = false;
        std::stringstream hs(line);
        std::vector<std::string> cols;
        for (std::string col; std::getline(hs, col, ',');) cols.push_back(col);
        csv_terms = train_log::LossTerms(cols);
        continue;
      }
      if (std::stoll(line.substr(0, line.find(','))) <= iter) kept += line + "\n";
    }
    WriteFileAtomic(csv, kept);
  }

  // One log.csv row (train_log.h), after the header when the log has none
  // yet: the first step's loss terms fix the columns.
  void WriteLogRow(const StepRecord& rec, double elapsed_s, std::ofstream* log) {
    std::ofstream& out = *log;
    if (csv_terms.empty()) {
      for (const auto& t : rec.terms) csv_terms.push_back(t.first);
      out << train_log::HeaderLine(csv_terms);
    }
    out << rec.iter << "," << fmt::format("{:.6g}", rec.lr) << ","
        << fmt::format("{:.6g}", rec.total);
    for (const auto& n : csv_terms) {
      double v = 0;
      for (const auto& t : rec.terms) {
        if (t.first == n) v = t.second;
      }
      out << "," << fmt::format("{:.6g}", v);
    }
    auto opt_val = [](double v) { return v < 0 ? std::string() : fmt::format("{:.4g}", v); };
    out << "," << fmt::format("{:.4g}", rec.grad_norm) << "," << fmt::format("{:.4f}", rec.step_s)
        << "," << fmt::format("{:.4f},{:.4f},{:.4f}", rec.forward_s, rec.backward_s, rec.optim_s)
        << "," << fmt::format("{:.4f}", rec.data_wait_s) << "," << (rec.skipped ? 1 : 0) << ","
        << opt_val(rec.val_rot_deg) << "," << opt_val(rec.val_trans_cm) << ","
        << opt_val(rec.val_size_cm) << "," << fmt::format("{:.1f}", elapsed_s) << "\n";
    out.flush();
  }

  // A progress bar on a terminal, else a log line every log_every steps;
  // `per_step_s` is the mean step time so far (with the data wait).
  void ReportProgress(const StepRecord& rec, double per_step_s, bool tty) const {
    const double eta = per_step_s * static_cast<double>(opt.iters - iter);
    if (tty) {
      const int width = 30;
      const int done = static_cast<int>(width * iter / opt.iters);
      std::fprintf(stderr, "\rstage %d [%s%s] %lld/%lld loss %.4f %.2f s/it ETA %02d:%02d:%02d ",
                   opt.stage, std::string(done, '#').c_str(),
                   std::string(width - done, '.').c_str(), static_cast<long long>(iter),
                   static_cast<long long>(opt.iters), rec.total, per_step_s,
                   static_cast<int>(eta / 3600), static_cast<int>(eta / 60) % 60,
                   static_cast<int>(eta) % 60);
      std::fflush(stderr);
    } else if (iter % opt.log_every == 0) {
      spdlog::info("stage {} iter {}/{} loss {:.4f} lr {:.3g} {:.2f} s/it{}", opt.stage, iter,
                   opt.iters, rec.total, rec.lr, per_step_s,
                   rec.val_rot_deg >= 0 ? fmt::format(" val rot {:.2f} deg trans {:.2f} cm",
                                                      rec.val_rot_deg, rec.val_trans_cm)
                                        : "");
    }
  }
};

double Trainer::LrFactor(const TrainOptions& o, int64_t it) {
  // flat_and_anneal: linear warm-up, flat, cosine from anneal_point · iters.
  double f = 1.0;
  if (it < o.warmup_iters) {
    const double a = static_cast<double>(it) / static_cast<double>(o.warmup_iters);
    f = o.warmup_factor * (1 - a) + a;
  }
  const double anneal_start = o.anneal_point * static_cast<double>(o.iters);
  if (it >= anneal_start && o.iters > anneal_start) {
    const double p = (it - anneal_start) / (static_cast<double>(o.iters) - anneal_start);
    f *= 0.5 * (1 + std::cos(kPi * p));
  }
  return f;
}

Trainer::Trainer(const TrainOptions& options, std::vector<CategoryPriorData> priors,
                 SampleSource* source, std::vector<TrainSample> validation)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  RBPSIM_CHECK(source != nullptr);
  if (priors.size() != static_cast<size_t>(kNumCategories))
    ThrowInputError("need priors for all 6 categories");
  // A denser prior is subsampled with a stride (every 4th point of the
  // 1024-point prior for the cpu preset's 256, as NetConfig::Cpu documents).
  const int64_t M = options.net.prior_points;
  for (auto& p : priors) {
    const int64_t rows = p.points.rows();
    if (rows == M) continue;
    if (rows < M || rows % M != 0) {
      ThrowInputError("shape prior has {} points, the network takes {} (or a multiple)", rows, M);
    }
    Points3f sub(M, 3);
    for (int64_t i = 0; i < M; ++i) sub.row(i) = p.points.row(i * (rows / M));
    p.points = std::move(sub);
  }
  Impl& m = *impl_;
  m.opt = options;
  m.loss = MakeLossOptions(options);
  m.priors = std::move(priors);
  m.source = source;
  m.validation = std::move(validation);
  if (options.threads > 0) at::set_num_threads(options.threads);
  torch::manual_seed(options.seed);
  m.net = PoseNet9D(options.net);
  if (!options.init_weights.empty()) m.InitFrom(options.init_weights);
  m.params = m.net->parameters();
  RangerOptions r{options.lr,  options.alpha, options.lookahead_k,
                  5.0,         options.beta1, options.beta2,
                  options.eps, 0.0,           true};
  m.ranger = std::make_unique<Ranger>(m.params, r);
  m.source_state = source->State();
}

Trainer::~Trainer() = default;

int64_t Trainer::iteration() const { return impl_->iter; }

std::vector<float> Trainer::FlatState() const {
  std::vector<float> flat;
  for (const auto& [k, v] : NamedState(impl_->net)) {
    const auto f = v.detach().to(torch::kFloat).contiguous().view({-1});
    flat.insert(flat.end(), f.data_ptr<float>(), f.data_ptr<float>() + f.numel());
  }
  return flat;
}

StepRecord Trainer::Validate() {
  Impl& m = *impl_;
  StepRecord rec;
  if (m.validation.empty()) return rec;
  std::vector<TrainSample> samples = m.validation;
  for (size_t b = 0; b < samples.size(); ++b) {
    Rng rs = Rng::Derive(m.opt.seed ^ 0x7a11d, {b});
    ResamplePoints(&samples[b], m.opt.net.num_points, rs);
  }
  Batch batch;
  m.Tensorize(samples, 0, PoolMode::kStrided, &batch);
  torch::NoGradGuard no_grad;
  m.net->eval();
  const PoseNetOutputs out = m.net->Forward(batch.in, ForwardOptions{});
  m.net->train();
  double rot = 0, tr = 0, sz = 0;
  const auto g = out.p_green_R.accessor<float, 2>(), r = out.p_red_R.accessor<float, 2>(),
             T = out.Pred_T.accessor<float, 2>(), S = out.Pred_s.accessor<float, 2>();
  const auto fg = out.f_green_R.accessor<float, 1>(), fr = out.f_red_R.accessor<float, 1>();
  for (size_t b = 0; b < samples.size(); ++b) {
    const ObjectSample& o = samples[b].object;
    const bool ysym = YSym(o);
    const Mat3d Rp = RotationFromAxes(Vec3d(g[b][0], g[b][1], g[b][2]),
                                      Vec3d(r[b][0], r[b][1], r[b][2]), fg[b], fr[b], ysym);
    const Mat3d& Rg = o.gt->camera_from_object.R;
    if (ysym) {
      rot += std::acos(std::clamp(Rp.col(1).dot(Rg.col(1)), -1.0, 1.0));
    } else {
      rot += RotationAngle(Rp, Rg);
    }
    tr += (Vec3d(T[b][0], T[b][1], T[b][2]) - o.gt->camera_from_object.t).norm();
    sz += (Vec3d(S[b][0], S[b][1], S[b][2]) - o.gt->size).norm();
  }
  const double n = static_cast<double>(samples.size());
  rec.val_rot_deg = rot / n * 180.0 / kPi;
  rec.val_trans_cm = tr / n * 100.0;
  rec.val_size_cm = sz / n * 100.0;
  return rec;
}

TrainSummary Trainer::Run(const std::string& out_dir, bool resume, const std::atomic<bool>* stop,
                          const std::function<void(const StepRecord&)>& on_step) {
  Impl& m = *impl_;
  const fs::path dir(out_dir);
  m.OpenRunFolder(dir, resume);

  TrainSummary summary;
  summary.first_iter = m.iter + 1;
  const bool tty = m.opt.progress && isatty(fileno(stderr));
  std::ofstream log(dir / "log.csv", std::ios::app);
  double step_sum = 0;
  int64_t steps = 0;
  const auto run_start = Clock::now();
  // The batch of the next step is made while this one trains (opt.prefetch),
  // else when it is asked for.
  std::future<Batch> next;
  auto launch = [&](int64_t step) {
    if (step > m.opt.iters) return;
    if (m.opt.prefetch) {
      next = std::async(std::launch::async, [&m, step] { return m.MakeBatch(step); });
    } else {
      next = std::async(std::launch::deferred, [&m, step] { return m.MakeBatch(step); });
    }
  };
  launch(m.iter + 1);
  while (m.iter < m.opt.iters) {
    if (stop && stop->load()) {
      summary.interrupted = true;
      break;
    }
    const auto wait_start = Clock::now();
    Batch batch = next.get();
    const double wait = Seconds(wait_start, Clock::now());
    m.produce_s += batch.produce_s;
    m.produced += batch.produced;
    launch(batch.step + 1);
    StepRecord rec = m.TrainStep(batch);
    rec.data_wait_s = wait;
    m.iter = batch.step;
    m.source_state = batch.source_state;
    if (m.iter % m.opt.val_every == 0 || m.iter == m.opt.iters) {
      const StepRecord v = Validate();
      rec.val_rot_deg = v.val_rot_deg;
      rec.val_trans_cm = v.val_trans_cm;
      rec.val_size_cm = v.val_size_cm;
    }
    m.WriteLogRow(rec, Seconds(run_start, Clock::now()), &log);
    step_sum += rec.step_s + rec.data_wait_s;
    ++steps;
    if (on_step) on_step(rec);
    m.ReportProgress(rec, step_sum / static_cast<double>(steps), tty);
    summary.last = rec;
    if (m.iter % m.opt.checkpoint_every == 0 && m.iter < m.opt.iters) m.SaveState(dir);
  }
  if (m.opt.prefetch && next.valid())
    next.wait();  // the prefetch thread must not outlive this call
  if (tty) std::fprintf(stderr, "\n");
  m.SaveState(dir);
  summary.last_iter = m.iter;
  summary.mean_step_s = steps ? step_sum / static_cast<double>(steps) : 0;
  summary.samples_per_s_source =
      m.produce_s > 0 ? static_cast<double>(m.produced) / m.produce_s : 0;
  return summary;
}

}  // namespace rbpsim::pose
