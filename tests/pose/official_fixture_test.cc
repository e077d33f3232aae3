// The official-layout fixture (tools/make_official_fixture.py): a torch.save
// state_dict with "posenet.*" and "seman_encoder.*" keys, inputs, and the
// outputs of an independent Python implementation of the official forward pass.
// RBPSIM_PAPER_FIXTURE names a folder made with `--size paper` to run the same
// checks on the full paper-size network: CTest pose/official_fixture_paper does
// that on the fixture its setup test pose/paper_fixture_setup builds.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "pose/checkpoint.h"
#include "pose/fast_inference.h"
#include "pose/point_io.h"
#include "pose/posenet.h"
#include "pose/rbp_pose.h"

namespace rbpsim::pose {
namespace {

struct Fixture {
  std::string dir;
  NetConfig config;
  nlohmann::json expected;
  std::vector<Category> categories;
  PoseNetInputs inputs;
};

Fixture Load(const std::string& dir) {
  Fixture f;
  f.dir = dir;
  std::ifstream in(dir + "/expected.json");
  f.expected = nlohmann::json::parse(in);
  f.config = NetConfig::FromJson(f.expected["config"].dump(), dir);
  const int B = static_cast<int>(f.expected["categories"].size());
  std::vector<torch::Tensor> pts, priors;
  for (int b = 0; b < B; ++b) {
    f.categories.push_back(CategoryFromId(f.expected["categories"][b]));
    const NpyArray p = LoadNpyArray(dir + "/points_" + std::to_string(b) + ".npy");
    const NpyArray q = LoadNpyArray(dir + "/prior_" + std::to_string(b) + ".npy");
    pts.push_back(torch::from_blob(const_cast<float*>(p.data.data()), {p.shape[0], 3}).clone());
    priors.push_back(torch::from_blob(const_cast<float*>(q.data.data()), {q.shape[0], 3}).clone());
  }
  f.inputs.points = torch::stack(pts);
  f.inputs.prior = torch::stack(priors);
  f.inputs.obj_id = torch::tensor(f.expected["categories"].get<std::vector<int64_t>>());
  std::vector<float> ms;
  for (const auto& row : f.expected["mean_shape"]) {
    for (float v : row) ms.push_back(v);
  }
  f.inputs.mean_shape = torch::tensor(ms).view({B, 3});
  std::vector<Rng> r(B);
  f.inputs.obs_subsets = MakePoolSubsets(f.config, f.config.num_points, PoolMode::kStrided, r);
  f.inputs.prior_subsets = MakePoolSubsets(f.config, f.config.prior_points, PoolMode::kStrided, r);
  return f;
}

torch::Tensor Expected(const Fixture& f, const std::string& name) {
  if (f.expected["outputs"].contains(name)) {
    const auto& v = f.expected["outputs"][name];
    std::vector<float> flat;
    for (const auto& row : v) {
      if (row.is_array()) {
        for (float x : row) flat.push_back(x);
      } else {
        flat.push_back(row);
      }
    }
    return torch::tensor(flat).view({static_cast<int64_t>(v.size()), -1});
  }
  const NpyArray a = LoadNpyArray(f.dir + "/" + name + ".npy");
  return torch::from_blob(const_cast<float*>(a.data.data()), {a.shape[0], a.shape[1]}).clone();
}

double Compare(const Fixture& f, const std::string& name, const torch::Tensor& got,
               const char* path) {
  const auto want = Expected(f, name);
  const auto g = got.reshape({got.size(0), -1});
  EXPECT_EQ(g.sizes(), want.sizes()) << name;
  const double d = (g - want).abs().max().item<double>();
  const double scale = want.abs().max().item<double>();
  std::printf("  %-8s %-16s max |diff| %.3g (max |value| %.3g)\n", path, name.c_str(), d, scale);
  return d / std::max(1.0, scale);  // absolute for O(1) values, relative for larger ones
}

const char* kPoseOutputs[] = {"p_green_R", "p_red_R", "f_green_R", "f_red_R", "Pred_T", "Pred_s"};

// Max |difference| allowed against the Python outputs (set just above what was
// measured; src/pose/README.md lists the measured values).
struct Tolerances {
  double outputs;   ///< the six pose outputs (O(1), absolute), every path
  double branches;  ///< deform_field ... point_mask_conf, relative to max(1, max |value|)
  double rotation;  ///< the runner's final R, absolute per element
};

void CheckFixture(const std::string& dir, const Tolerances& tol) {
  Fixture f = Load(dir);
  PoseNet9D net(f.config);
  const LoadReport report = LoadOfficialStateDict(net, dir + "/weights.pth");
  EXPECT_TRUE(report.ok()) << report.Summary();
  EXPECT_EQ(report.skipped.size(), 2u);
  EXPECT_EQ(report.loaded.size(), NamedState(net).size());
  net->eval();
  torch::NoGradGuard no_grad;

  // Reference modules, every branch.
  ForwardOptions all;
  all.face_branch = true;
  const auto ref = net->Forward(f.inputs, all);
  const torch::Tensor ref_out[] = {ref.p_green_R, ref.p_red_R, ref.f_green_R,
                                   ref.f_red_R,   ref.Pred_T,  ref.Pred_s};
  for (int i = 0; i < 6; ++i)
    EXPECT_LE(Compare(f, kPoseOutputs[i], ref_out[i], "ref"), tol.outputs) << kPoseOutputs[i];
  EXPECT_LE(Compare(f, "deform_field", ref.deform_field, "ref"), tol.branches);
  EXPECT_LE(Compare(f, "nocs_pred", ref.nocs_pred, "ref"), tol.branches);
  EXPECT_LE(Compare(f, "recon", ref.recon, "ref"), tol.branches);
  EXPECT_LE(Compare(f, "face_shift", ref.face_shift, "ref"), tol.branches);
  EXPECT_LE(Compare(f, "point_mask_conf", ref.point_mask_conf, "ref"), tol.branches);

  // Fused encoder inside the reference heads, and the fast inference path.
  ForwardOptions fused;
  fused.fused = true;
  const auto fz = net->Forward(f.inputs, fused);
  FastPoseNet fast(net);
  const auto fs =
      fast.Infer(f.inputs.points, f.inputs.obj_id, f.inputs.mean_shape, f.inputs.obs_subsets);
  const torch::Tensor fz_out[] = {fz.p_green_R, fz.p_red_R, fz.f_green_R,
                                  fz.f_red_R,   fz.Pred_T,  fz.Pred_s};
  const torch::Tensor fs_out[] = {fs.p_green_R, fs.p_red_R, fs.f_green_R,
                                  fs.f_red_R,   fs.Pred_T,  fs.Pred_s};
  for (int i = 0; i < 6; ++i) {
    EXPECT_LE(Compare(f, kPoseOutputs[i], fz_out[i], "fused"), tol.outputs) << kPoseOutputs[i];
    EXPECT_LE(Compare(f, kPoseOutputs[i], fs_out[i], "fast"), tol.outputs) << kPoseOutputs[i];
  }

  // The torch-free runner (what `rbpsim pose-net` uses), including the final R.
  RunnerOptions ro;
  ro.config = f.config;
  ro.weights = dir + "/weights.pth";
  PoseNetRunner runner(ro);
  std::vector<Points3f> clouds;
  for (int b = 0; b < f.inputs.points.size(0); ++b) {
    const auto p = f.inputs.points[b].contiguous();
    clouds.push_back(Eigen::Map<const Points3f>(p.data_ptr<float>(), p.size(0), 3));
  }
  const auto raw = runner.Run(clouds, f.categories);
  for (size_t b = 0; b < raw.size(); ++b) {
    Mat3d R;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) R(i, j) = f.expected["R"][b][i][j];
    }
    const double dr = (raw[b].box.camera_from_object.R - R).cwiseAbs().maxCoeff();
    std::printf("  runner   R[%zu]             max |diff| %.3g\n", b, dr);
    EXPECT_LE(dr, tol.rotation);
  }
}

TEST(OfficialFixture, SmallOfficialLayoutLoadsAndMatches) {
  // Measured (2026-12-17, 2 threads): outputs 3.6e-6 (fast p_red_R), branches 1.2e-6
  // (point_mask_conf), R 2.6e-6.
  CheckFixture(std::string(RBPSIM_SOURCE_DIR) + "/tests/pose/data/official_small",
               {/*outputs=*/4e-6, /*branches=*/2e-6, /*rotation=*/3.5e-6});
}

TEST(OfficialFixture, PaperSizeWhenGenerated) {
  const char* dir = std::getenv("RBPSIM_PAPER_FIXTURE");
  if (!dir) {
    GTEST_SKIP() << "runs as CTest pose/official_fixture_paper (or set RBPSIM_PAPER_FIXTURE to a "
                    "folder from tools/make_official_fixture.py --size paper)";
  }
  // The bounds src/pose/README.md states. Measured (2026-12-17, 2 threads): outputs
  // 1.9e-6 (fast p_red_R), branches 2.2e-6 (point_mask_conf), R 2.9e-6.
  CheckFixture(dir, {/*outputs=*/2.5e-6, /*branches=*/3e-6, /*rotation=*/3.9e-6});
}

TEST(OfficialFixture, LoaderReportsProblemsByName) {
  const std::string dir = std::string(RBPSIM_SOURCE_DIR) + "/tests/pose/data/official_small";
  Fixture f = Load(dir);
  NetConfig wider = f.config;
  wider.head[0] += 1;  // heads' conv1 / bn1 / conv2 shapes now differ
  PoseNet9D net(wider);
  try {
    LoadOfficialStateDict(net, dir + "/weights.pth");
    FAIL() << "strict load of mismatched shapes must throw";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("weights.pth"), std::string::npos) << msg;
    EXPECT_NE(msg.find("posenet.rot_green.conv1.weight: file [48, 262, 1] vs network [49, 262, 1]"),
              std::string::npos)
        << msg;
  }
  const LoadReport lax = LoadOfficialStateDict(net, dir + "/weights.pth", /*strict=*/false);
  EXPECT_FALSE(lax.mismatched.empty());
  EXPECT_TRUE(lax.missing.empty());
  EXPECT_FALSE(lax.loaded.empty());

  NetConfig fewer = f.config;
  fewer.prior_points = 192;  // assignment.4 then has 6·192 outputs
  PoseNet9D net2(fewer);
  const LoadReport r2 = LoadOfficialStateDict(net2, dir + "/weights.pth", false);
  ASSERT_EQ(r2.mismatched.size(), 2u);
  EXPECT_EQ(r2.mismatched[0].rfind("posenet.assignment.4.weight", 0), 0u);

  // Truncated and foreign files: InputError naming the file.
  const std::string bytes = ReadFile(dir + "/weights.pth");
  const fs::path tmp =
      fs::temp_directory_path() / ("rbpsim_trunc_" + std::to_string(::getpid()) + ".pth");
  WriteFileAtomic(tmp, bytes.substr(0, bytes.size() / 2));
  PoseNet9D net3(f.config);
  try {
    LoadOfficialStateDict(net3, tmp.string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(tmp.string()), std::string::npos) << e.what();
  }
  WriteFileAtomic(tmp, "PK not really a zip");
  EXPECT_THROW(LoadOfficialStateDict(net3, tmp.string()), InputError);
  EXPECT_THROW(LoadOfficialStateDict(net3, "/nonexistent/weights.pth"), InputError);
  fs::remove(tmp);
}

}  // namespace
}  // namespace rbpsim::pose
