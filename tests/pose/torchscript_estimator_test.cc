// torchscript:PATH against TorchScript modules this test compiles and saves
// with LibTorch (torch::jit::Module::define: the same archive torch.jit.save
// writes): the estimate is exactly what the module returns, the module sees
// the documented inputs (points, category id, prior), and every breach of
// the contract is an InputError naming the file and the object.

#include "pose/torchscript_estimator.h"

#include <gtest/gtest.h>
#include <torch/script.h>
#include <unistd.h>

#include <string>

#include "core/error.h"
#include "core/fs.h"

namespace rbpsim::pose {
namespace {

fs::path SaveModule(const std::string& name, const std::string& forward) {
  torch::jit::Module m("Estimator");
  m.define(forward);
  const fs::path path =
      fs::temp_directory_path() / ("rbpsim_ts_" + std::to_string(::getpid()) + "_" + name + ".pt");
  m.save(path.string());
  return path;
}

TorchscriptOptions Options(const fs::path& path) {
  TorchscriptOptions o;
  o.path = path.string();
  for (Category c : kAllCategories) {
    // Prior of category c: M = c + 2 points, all at (c, c, c) / 10.
    o.priors[CategoryId(c)] = Points3f::Constant(CategoryId(c) + 2, 3, CategoryId(c) / 10.0f);
  }
  return o;
}

ObjectSample Sample(Category category, int n) {
  ObjectSample s;
  s.frame = 4;
  s.instance = 2;
  s.category = category;
  s.points.resize(n, 3);
  for (int i = 0; i < n; ++i) s.points.row(i) << 0.01f * i, -0.02f * i, 0.5f + 0.001f * i;
  return s;
}

// R = a quarter turn about z, t = the centroid, s = (category id + 1, number of
// prior points, number of observed points) / 10, score = prior[0, 0] + 0.5.
constexpr const char* kEcho = R"(
def forward(self, points: Tensor, category: Tensor, prior: Tensor):
    R = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    t = points.mean(0)
    s = torch.stack([(category + 1).float(), torch.tensor(float(prior.size(0))),
                     torch.tensor(float(points.size(0)))]) / 10.0
    return R, t, s, prior[0, 0] + 0.5
)";

TEST(TorchscriptEstimator, ReturnsWhatTheModuleComputesFromTheDocumentedInputs) {
  TorchscriptEstimator estimator(Options(SaveModule("echo", kEcho)));
  EXPECT_EQ(estimator.Name().rfind("torchscript:", 0), 0u);
  const std::vector<ObjectSample> batch = {Sample(Category::kMug, 5), Sample(Category::kBowl, 3)};
  const std::vector<PoseEstimate> out = estimator.Estimate(batch);
  ASSERT_EQ(out.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const ObjectSample& s = batch[k];
    const PoseEstimate& e = out[k];
    ASSERT_TRUE(e.ok) << e.failure;
    Mat3d R;
    R << 0, -1, 0, 1, 0, 0, 0, 0, 1;
    EXPECT_EQ(e.box.camera_from_object.R, R);
    const Eigen::Vector3f mean = s.points.colwise().mean().transpose();
    EXPECT_NEAR((e.box.camera_from_object.t - mean.cast<double>()).norm(), 0, 1e-6);
    const int id = CategoryId(s.category);
    EXPECT_FLOAT_EQ(e.box.size.x(), (id + 1) / 10.0f);
    EXPECT_FLOAT_EQ(e.box.size.y(), (id + 2) / 10.0f);
    EXPECT_FLOAT_EQ(e.box.size.z(), s.points.rows() / 10.0f);
    EXPECT_FLOAT_EQ(e.score, id / 10.0f + 0.5f);
  }
}

TEST(TorchscriptEstimator, NonFiniteOutputIsNoEstimateAndThreeOutputsScoreOne) {
  TorchscriptEstimator nan(Options(SaveModule("nan", R"(
def forward(self, points: Tensor, category: Tensor, prior: Tensor):
    return torch.eye(3), torch.full([3], float('nan')), torch.ones([3]).double()
)")));
  const PoseEstimate e = nan.Estimate({Sample(Category::kCan, 4)})[0];
  EXPECT_FALSE(e.ok);
  EXPECT_EQ(e.failure, "non-finite estimate");
  TorchscriptEstimator three(Options(SaveModule("three", R"(
def forward(self, points: Tensor, category: Tensor, prior: Tensor):
    return torch.eye(3), torch.zeros(3), torch.ones([3]).double()
)")));
  const PoseEstimate f = three.Estimate({Sample(Category::kCan, 4)})[0];
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.score, 1.0);
  EXPECT_EQ(f.box.size, Vec3d::Ones());
}

void ExpectRejected(const std::string& name, const std::string& forward, const std::string& what) {
  const fs::path path = SaveModule(name, forward);
  TorchscriptEstimator estimator(Options(path));
  try {
    estimator.Estimate({Sample(Category::kLaptop, 6)});
    ADD_FAILURE() << name << ": accepted";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("frame 4 instance 2 (laptop)"), std::string::npos) << message;
    EXPECT_NE(message.find(what), std::string::npos) << message;
  }
}

TEST(TorchscriptEstimator, ContractBreachesNameTheFileAndTheObject) {
  const std::string head = "def forward(self, points: Tensor, category: Tensor, prior: Tensor):\n";
  ExpectRejected("wrong_shape", head + "    return torch.eye(3), torch.zeros(4), torch.ones(3)\n",
                 "output t must be a floating tensor of shape [3]");
  ExpectRejected("int_dtype",
                 head + "    return torch.eye(3), torch.zeros(3), torch.ones([3]).long()\n",
                 "output s must be a floating tensor");
  ExpectRejected("not_tuple", head + "    return torch.eye(3)\n", "must return a tuple");
  ExpectRejected("two", head + "    return torch.eye(3), torch.zeros(3)\n", "tuple of 2");
  ExpectRejected("reflection", head + "    return -torch.eye(3), torch.zeros(3), torch.ones(3)\n",
                 "R is not a rotation");
  ExpectRejected("raises", head + "    return points[1000], torch.zeros(3), torch.ones(3)\n",
                 "the model raised");
  ExpectRejected("negative", head + "    return torch.eye(3), torch.zeros(3), -torch.ones(3)\n",
                 "s must be positive");
}

TEST(TorchscriptEstimator, MissingOrBadFileIsAnInputErrorNamingIt) {
  TorchscriptOptions o = Options("/nonexistent/model.pt");
  EXPECT_THROW(TorchscriptEstimator{o}, InputError);
  const fs::path junk =
      fs::temp_directory_path() / ("rbpsim_ts_junk_" + std::to_string(::getpid()));
  WriteFileAtomic(junk, "not a zip archive");
  o.path = junk.string();
  try {
    TorchscriptEstimator estimator(o);
    ADD_FAILURE() << "junk accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(junk.string() + ": not a TorchScript archive"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace rbpsim::pose
