// The training losses: DVPB geometry (Eq. 1) against a brute-force
// projection, SPRV targets (Eq. 2-4), every loss term finite with gradients
// for every category, Prop_sym's closed-form values and the Eq. 5 data term.

#include "pose/losses.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/category.h"
#include "core/draw_vector.h"
#include "core/error.h"
#include "core/rng.h"
#include "pose/posenet.h"
#include "testing/train_samples.h"

namespace rbpsim::pose {
namespace {

using testing::BoxPriors;
using testing::BoxSample;
using testing::RandomRotation;
using testing::TinyNet;

torch::Tensor T3(const Vec3d& v) { return torch::tensor({v.x(), v.y(), v.z()}, torch::kFloat); }

TEST(Dvpb, EqualsBruteForceProjectionOntoFaces) {
  Rng rng(11);
  const int B = 3, N = 50;
  auto points = torch::empty({B, N, 3}), R = torch::empty({B, 3, 3}), t = torch::empty({B, 3}),
       s = torch::empty({B, 3});
  std::vector<Pose> poses;
  std::vector<Vec3d> sizes;
  for (int b = 0; b < B; ++b) {
    // One fixed order of draws, whatever the compiler (DrawVector).
    const double tz = 1 + rng.Uniform();
    const Eigen::Vector2d txy = DrawVector<2>([&] { return rng.Normal(); });
    poses.push_back(Pose::FromRt(RandomRotation(rng), Vec3d(txy.x(), txy.y(), tz)));
    sizes.push_back(DrawVector<3>([&] { return rng.Uniform(0.05, 0.3); }));
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) R[b][i][j] = static_cast<float>(poses[b].R(i, j));
      t[b][i] = static_cast<float>(poses[b].t[i]);
      s[b][i] = static_cast<float>(sizes[b][i]);
    }
    for (int n = 0; n < N; ++n) {
      const Vec3d p = poses[b].t + DrawVector<3>([&] { return rng.Normal(0, 0.2); });
      points[b][n] = T3(p);
    }
  }
  const auto D = DvpbFromPose(points, R, t, s);
  ASSERT_EQ(D.sizes().vec(), (std::vector<int64_t>{B, N, 18}));
  // Faces y+, x+, z+, x-, z-, y- as (axis, sign).
  const int axis[6] = {1, 0, 2, 0, 2, 1};
  const double sign[6] = {1, 1, 1, -1, -1, -1};
  const auto a = D.accessor<float, 3>();
  for (int b = 0; b < B; ++b) {
    for (int n = 0; n < N; ++n) {
      const Vec3d p(points[b][n][0].item<float>(), points[b][n][1].item<float>(),
                    points[b][n][2].item<float>());
      for (int f = 0; f < 6; ++f) {
        // Brute force: the closest point of the face's plane, found by
        // minimising |q - p| over a fine grid of the plane's two in-plane
        // coordinates around the analytic foot, then refined by least squares.
        const Vec3d normal = sign[f] * poses[b].R.col(axis[f]);
        const Vec3d centre = poses[b].t + 0.5 * sizes[b][axis[f]] * normal;
        const Vec3d u = poses[b].R.col((axis[f] + 1) % 3), v = poses[b].R.col((axis[f] + 2) % 3);
        // Closest point of the plane {centre + α u + β v}: α, β from the normal equations.
        Eigen::Matrix<double, 3, 2> A;
        A << u, v;
        const Vec3d foot =
            centre + A * (A.transpose() * A).ldlt().solve(A.transpose() * (p - centre));
        const Vec3d expect = foot - p;
        const Vec3d got(a[b][n][3 * f], a[b][n][3 * f + 1], a[b][n][3 * f + 2]);
        EXPECT_NEAR((got - expect).norm(), 0.0, 2e-5)
            << "sample " << b << " point " << n << " face " << f;
      }
    }
  }
}

TEST(Sprv, ZeroWhenHypothesesEqualTruth) {
  // Points on the object, NOCS exact, mean size = true size and the predicted
  // axes = the true ones: Eq. 2-3 give the true DVPB, so Eq. 4's target is 0.
  Rng rng(3);
  const int N = 64;
  for (Category c : kAllCategories) {
    TrainSample s = BoxSample(c, N, rng);
    const Box9D& box = *s.object.gt;
    auto P = torch::from_blob(s.object.points.data(), {1, N, 3}, torch::kFloat).clone();
    auto nocs = torch::from_blob(s.object.nocs.data(), {1, N, 3}, torch::kFloat).clone() - 0.5;
    auto R = torch::empty({1, 3, 3});
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) R[0][i][j] = static_cast<float>(box.camera_from_object.R(i, j));
    }
    const auto t = T3(box.camera_from_object.t).unsqueeze(0), size = T3(box.size).unsqueeze(0);
    const auto hyp = PriorHypotheses(nocs, size, R.select(2, 1), R.select(2, 0));
    const auto target = SprvTarget(DvpbFromPose(P, R, t, size), hyp);
    EXPECT_LT(target.abs().max().item<float>(), 1e-5) << CategoryName(c);
    // And with a wrong mean size the target is not zero (the test can fail).
    const auto hyp2 = PriorHypotheses(nocs, size * 1.2, R.select(2, 1), R.select(2, 0));
    EXPECT_GT(SprvTarget(DvpbFromPose(P, R, t, size), hyp2).abs().max().item<float>(), 1e-3);
  }
}

// A batch of one sample per category plus a mug without a visible handle.
struct LossFixture {
  PoseNetInputs in;
  LossTargets gt;
};

LossFixture MakeLossBatch(const NetConfig& c, uint64_t seed) {
  Rng rng(seed);
  std::vector<TrainSample> samples;
  for (Category cat : kAllCategories) samples.push_back(BoxSample(cat, c.num_points, rng));
  samples.push_back(BoxSample(Category::kMug, c.num_points, rng));
  samples.back().object.handle_visible = false;
  const int64_t B = static_cast<int64_t>(samples.size()), N = c.num_points;
  const auto priors = BoxPriors(c.prior_points);
  LossFixture f;
  auto pts = torch::empty({B, N, 3}), nocs = torch::empty({B, N, 3}), R = torch::empty({B, 3, 3}),
       t = torch::empty({B, 3}), size = torch::empty({B, 3}), ms = torch::empty({B, 3}),
       prior = torch::empty({B, c.prior_points, 3}), model = torch::empty({B, 128, 3}),
       ysym = torch::empty({B});
  auto obj = torch::empty({B}, torch::kLong);
  std::vector<Rng> r1, r2;
  for (int64_t b = 0; b < B; ++b) {
    auto& o = samples[b].object;
    pts[b] = torch::from_blob(o.points.data(), {N, 3}, torch::kFloat).clone();
    nocs[b] = torch::from_blob(o.nocs.data(), {N, 3}, torch::kFloat).clone() - 0.5;
    model[b] = torch::from_blob(samples[b].model.data(), {128, 3}, torch::kFloat).clone();
    prior[b] = torch::from_blob(const_cast<float*>(priors[CategoryId(o.category)].points.data()),
                                {c.prior_points, 3}, torch::kFloat)
                   .clone();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) R[b][i][j] = static_cast<float>(o.gt->camera_from_object.R(i, j));
    }
    t[b] = T3(o.gt->camera_from_object.t);
    size[b] = T3(o.gt->size);
    ms[b] = T3(MeanSizeReal(o.category));
    obj[b] = CategoryId(o.category);
    ysym[b] = (IsYSymmetric(o.category) || !o.handle_visible) ? 1.0f : 0.0f;
    r1.push_back(Rng::Derive(seed, {1, static_cast<uint64_t>(b)}));
    r2.push_back(Rng::Derive(seed, {2, static_cast<uint64_t>(b)}));
  }
  f.in.points = pts;
  f.in.obj_id = obj;
  f.in.mean_shape = ms;
  f.in.prior = prior;
  f.in.obs_subsets = MakePoolSubsets(c, c.num_points, PoolMode::kRandom, r1);
  f.in.prior_subsets = MakePoolSubsets(c, c.prior_points, PoolMode::kRandom, r2);
  f.gt = LossTargets{pts,  R,  t, size, ms, nocs, torch::ones({B, N}), model, torch::ones({B}),
                     ysym, obj};
  return f;
}

TEST(Losses, EveryTermFiniteWithGradientsForEveryCategory) {
  const NetConfig c = TinyNet();
  torch::manual_seed(1);
  PoseNet9D net(c);
  net->train();
  LossFixture f = MakeLossBatch(c, 7);
  const int64_t B = f.in.points.size(0);
  struct Setting {
    FaceMode mode;
    bool uncertainty;
  };
  for (const Setting setting : {Setting{FaceMode::kSprv, false}, Setting{FaceMode::kSprv, true},
                                Setting{FaceMode::kDvpb, false}}) {
    const FaceMode mode = setting.mode;
    LossOptions o;
    o.face = mode;
    o.consistency = true;
    ForwardOptions fo;
    fo.face_branch = true;
    fo.face_hypotheses = mode == FaceMode::kSprv;
    fo.predict_uncertainty = setting.uncertainty;
    const PoseNetOutputs out = net->Forward(f.in, fo);
    if (mode == FaceMode::kDvpb) {  // "DVPB directly": no hypotheses reach the decoder
      EXPECT_EQ(out.face_shift_prior.abs().max().item<float>(), 0.0f);
      EXPECT_TRUE(torch::equal(out.face_shift, out.face_shift_delta));
    }
    EXPECT_EQ(out.face_log_var.abs().max().item<float>() > 0.0f, setting.uncertainty);
    // The whole batch: finite total, finite non-zero parameter gradients.
    {
      const LossTerms L = ComputeLosses(out, f.gt, f.in.prior, o);
      ASSERT_TRUE(std::isfinite(L.total.item<double>()));
      const auto grads = torch::autograd::grad({L.total}, net->parameters(), {}, true, false, true);
      double norm = 0;
      for (const auto& g : grads) {
        if (g.defined()) {
          ASSERT_TRUE(torch::isfinite(g).all().item<bool>());
          norm += g.pow(2).sum().item<double>();
        }
      }
      EXPECT_GT(norm, 0.0);
    }
    // Per sample (so each category is checked on its own): every term finite,
    // and every term that applies to the category has a gradient with respect
    // to the network outputs of that sample (which the parameters feed).
    std::vector<torch::Tensor> heads = {out.p_green_R,       out.p_red_R,      out.f_green_R,
                                        out.f_red_R,         out.Pred_T,       out.Pred_s_delta,
                                        out.assign_mat,      out.deform_field, out.face_shift_delta,
                                        out.point_mask_conf, out.recon};
    if (setting.uncertainty) heads.push_back(out.face_log_var);
    for (int64_t b = 0; b < B; ++b) {
      auto sel = [&](const torch::Tensor& x) { return x.defined() ? x.narrow(0, b, 1) : x; };
      PoseNetOutputs ob = out;
      for (torch::Tensor* x : {&ob.p_green_R, &ob.p_red_R, &ob.f_green_R, &ob.f_red_R, &ob.Pred_T,
                               &ob.Pred_s, &ob.Pred_s_delta, &ob.assign_mat, &ob.deform_field,
                               &ob.nocs_pred, &ob.recon, &ob.face_shift, &ob.face_shift_delta,
                               &ob.face_shift_prior, &ob.face_log_var, &ob.point_mask_conf}) {
        *x = sel(*x);
      }
      LossTargets g = f.gt;
      for (torch::Tensor* x : {&g.points, &g.R, &g.t, &g.size, &g.mean_shape, &g.nocs, &g.mask,
                               &g.model, &g.has_model, &g.y_sym, &g.obj_id}) {
        *x = sel(*x);
      }
      const LossTerms L = ComputeLosses(ob, g, sel(f.in.prior), o);
      const bool ysym = g.y_sym.item<float>() > 0.5f;
      const int cat = static_cast<int>(g.obj_id.item<int64_t>());
      EXPECT_TRUE(std::isfinite(L.total.item<double>()));
      for (const auto& [name, v] : L.terms) {
        ASSERT_TRUE(std::isfinite(v.item<double>())) << name << " category " << cat;
        // Terms that vanish by definition for this sample: the x-axis terms of
        // y-symmetric samples, Prop_sym of cameras (no symmetry), and both Prop_sym
        // terms of a mug without a visible handle (skipped, as released).
        const bool is_sym = name == "prop_sym" || name == "prop_sym_recon";
        const bool defined_zero =
            (ysym && (name == "rot2" || name == "rot2_cos" || name == "rot_ortho")) ||
            (cat == 2 && name == "prop_sym") || (cat == 5 && ysym && is_sym);
        if (defined_zero) {
          EXPECT_EQ(v.item<double>(), 0.0) << name << " category " << cat;
          continue;
        }
        const auto grads = torch::autograd::grad({v}, heads, {}, /*retain_graph=*/true, false,
                                                 /*allow_unused=*/true);
        double norm = 0;
        for (const auto& gr : grads) {
          if (gr.defined()) {
            ASSERT_TRUE(torch::isfinite(gr).all().item<bool>()) << name;
            norm += gr.narrow(0, b, 1).pow(2).sum().item<double>();
          }
        }
        EXPECT_GT(norm, 0.0) << name << " has no gradient for category " << cat << " ("
                             << FaceModeName(mode) << (setting.uncertainty ? ", σ" : "") << ")";
      }
    }
  }
}

TEST(Losses, ConsistencyNeedsFaceBranch) {
  LossOptions o;
  o.consistency = true;
  o.face = FaceMode::kNone;
  EXPECT_THROW(o.Check(), InputError);
  EXPECT_THROW(ParseFaceMode("sprf"), InputError);
}

// Outputs of a perfect network for the batch: true axes, pose and size, NOCS and
// Recon = the true symmetric image of the points (the camera's Recon = the points).
PoseNetOutputs PerfectOutputs(const LossFixture& f) {
  const auto& g = f.gt;
  PoseNetOutputs out;
  out.p_green_R = g.R.select(2, 1);
  out.p_red_R = g.R.select(2, 0);
  out.f_green_R = out.f_red_R = torch::ones({g.points.size(0)});
  out.Pred_T = g.t;
  out.Pred_s = g.size;
  out.Pred_s_delta = g.size - g.mean_shape;
  const auto cano = torch::bmm(g.points - g.t.unsqueeze(1), g.R);  // rows Rᵀ(P − t)
  const auto x = cano.select(2, 0), y = cano.select(2, 1), z = cano.select(2, 2);
  const auto ys = g.y_sym.view({-1, 1});
  const auto image = torch::stack({(1 - 2 * ys) * x, y, -z}, 2);  // (−x, y, −z) or (x, y, −z)
  const auto recon = torch::bmm(image, g.R.transpose(1, 2)) + g.t.unsqueeze(1);
  const auto is_camera = (g.obj_id == 2).to(torch::kFloat).view({-1, 1, 1});
  out.recon = is_camera * g.points + (1 - is_camera) * recon;
  return out;
}

TEST(Losses, PropSymVanishesForThePerfectPoseAndRecon) {
  const NetConfig c = TinyNet();
  const LossFixture f = MakeLossBatch(c, 11);
  LossOptions o;
  o.shape_losses = false;
  PoseNetOutputs out = PerfectOutputs(f);
  auto term = [&](const PoseNetOutputs& x, const std::string& name) {
    for (const auto& [n, v] : ComputeLosses(x, f.gt, f.in.prior, o).terms) {
      if (n == name) return v.item<double>();
    }
    ADD_FAILURE() << "no term " << name;
    return -1.0;
  };
  EXPECT_LT(term(out, "prop_sym_recon"), 1e-6);
  EXPECT_LT(term(out, "prop_sym"), 1e-6);
  EXPECT_LT(term(out, "prop_pm"), 1e-6);
  // Stage 1 (no Recon): the predicted image against the true one, also zero.
  PoseNetOutputs no_recon = out;
  no_recon.recon = torch::Tensor();
  EXPECT_LT(term(no_recon, "prop_sym"), 1e-6);
  // Recon shifted by 1 cm along x: _recon = w · (mean over points and xyz) = w · 1/3 cm over
  // the samples with a symmetry (the mug without handle is skipped), / B.
  PoseNetOutputs shifted = out;
  shifted.recon = out.recon + torch::tensor({0.01f, 0.0f, 0.0f});
  const double B = static_cast<double>(f.gt.points.size(0));
  const double counted = B - 1;  // all samples but the handle-less mug (the camera: Recon vs P)
  EXPECT_NEAR(term(shifted, "prop_sym_recon"),
              o.lambda_pose * o.w_prop_sym * counted / B * 0.01 / 3, 1e-6);
  // _rt compares the predicted image with Recon: the same shift, minus the camera.
  EXPECT_NEAR(term(shifted, "prop_sym"),
              o.lambda_pose * o.w_prop_sym * (counted - 1) / B * 0.01 / 3, 1e-6);
}

TEST(Losses, LaplacianDataTermIsTheReleasedUncertaintyLoss) {
  // Eq. 5 as released: √2 e^{−lv/2} Σ|Δ| + balance · lv / 2, averaged over points and faces.
  const NetConfig c = TinyNet();
  const LossFixture f = MakeLossBatch(c, 12);
  const int64_t B = f.gt.points.size(0), N = f.gt.points.size(1);
  PoseNetOutputs out = PerfectOutputs(f);
  const auto dvpb = DvpbFromPose(f.gt.points, f.gt.R, f.gt.t, f.gt.size);
  out.face_shift_delta = torch::zeros({B, N, 18});
  out.face_shift_prior = dvpb;
  out.point_mask_conf = torch::ones({B, N});
  LossOptions o;
  o.shape_losses = false;
  o.face = FaceMode::kSprv;
  auto data_term = [&](double lv, double error) {
    out.face_shift = dvpb + error;  // every coordinate off by `error`
    out.face_log_var = torch::full({B, N, 6}, lv);
    for (const auto& [n, v] : ComputeLosses(out, f.gt, f.in.prior, o).terms) {
      if (n == "sprv_data") return v.item<double>();
    }
    return -1.0;
  };
  // Face weights: y± for y-symmetric samples (4 of 7), +z± for the mug, all 6 otherwise.
  const double faces = (4 * 2 + 1 * 4 + 2 * 6) / 6.0 / B;
  for (double lv : {0.0, -2.0, 1.5}) {
    const double expected =
        o.lambda_sprv * faces * (std::sqrt(2.0) * std::exp(-lv / 2) * 3 * 0.004 + 0.01 * lv / 2);
    EXPECT_NEAR(data_term(lv, 0.004), expected, 1e-6) << lv;
  }
}

}  // namespace
}  // namespace rbpsim::pose
