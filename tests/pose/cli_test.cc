// `rbpsim pose-net` and `rbpsim info` run as a user runs them: exit codes, every
// value pose-net prints against the committed fixture's expected.json, and
// hostile point clouds and checkpoints (exit 2 naming the file, no crash or hang).

#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "core/fs.h"
#include "testing/run_rbpsim.h"
#include "write_torch_archive.h"

namespace rbpsim::pose {
namespace {

using ::rbpsim::testing::RunRbpsim;
using ::rbpsim::testing::RunResult;

const std::string kFixture = std::string(RBPSIM_SOURCE_DIR) + "/tests/pose/data/official_small";

// Max |difference| allowed between what pose-net prints (one object, batch 1, one
// thread) and the fixture's Python outputs (both objects, batch 2). Measured
// 2026-12-17: 1.8e-6 (p_red_R, fast path) and R 1.5e-6 (--reference).
constexpr double kOutputTol = 2.5e-6;
constexpr double kRotationTol = 2e-6;

fs::path Tmp(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("rbpsim_pose_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string PoseNet(const std::string& weights, const std::string& points, int category) {
  return "--threads 1 pose-net --config " + kFixture + "/expected.json --weights " + weights +
         " --points " + points + " --category " + std::to_string(category);
}

// The JSON object pose-net printed (logs may come before it on stderr).
nlohmann::json ParseOutput(const std::string& output) {
  const size_t begin = output.find("{\n");
  const size_t end = output.rfind('}');
  if (begin == std::string::npos || end == std::string::npos) return nullptr;
  return nlohmann::json::parse(output.substr(begin, end - begin + 1), nullptr, false);
}

// Max |a - b| over two equally shaped JSON numbers or (nested) arrays; infinity
// when the shapes differ.
double MaxDiff(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_number() && b.is_number()) return std::abs(a.get<double>() - b.get<double>());
  if (!a.is_array() || !b.is_array() || a.size() != b.size()) return INFINITY;
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, MaxDiff(a[i], b[i]));
  return d;
}

TEST(PoseNetCli, PrintsEveryFixtureOutputOfEachObject) {
  const nlohmann::json expected = nlohmann::json::parse(ReadFile(kFixture + "/expected.json"));
  const char* names[] = {"p_green_R", "p_red_R", "f_green_R", "f_red_R", "Pred_T", "Pred_s"};
  for (const std::string path : {"", " --reference"}) {
    for (int b = 0; b < 2; ++b) {
      const int category = expected["categories"][b];
      const RunResult r =
          RunRbpsim(PoseNet(kFixture + "/weights.pth",
                            kFixture + "/points_" + std::to_string(b) + ".npy", category) +
                    path);
      ASSERT_EQ(r.exit_code, 0) << r.output;
      const nlohmann::json got = ParseOutput(r.output);
      ASSERT_TRUE(got.is_object()) << r.output;
      for (const char* name : names) {
        const double d = MaxDiff(got[name], expected["outputs"][name][b]);
        std::printf("  object %d%s %-9s max |diff| %.3g\n", b, path.c_str(), name, d);
        EXPECT_LE(d, kOutputTol) << name << " of object " << b << path;
      }
      const double dr = MaxDiff(got["R"], expected["R"][b]);
      std::printf("  object %d%s R         max |diff| %.3g\n", b, path.c_str(), dr);
      EXPECT_LE(dr, kRotationTol) << "R of object " << b << path;
    }
  }
}

TEST(PoseNetCli, WeightsOfAnotherNetworkExitTwoNamingTheKey) {
  const RunResult r =
      RunRbpsim("pose-net --preset paper --weights " + kFixture + "/weights.pth --points " +
                kFixture + "/points_0.npy --category mug");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("shape mismatch: posenet.rot_green.conv1.weight"), std::string::npos)
      << r.output;
}

TEST(PoseNetCli, NpyShapeLargerThanTheFileExitsTwo) {
  // (6148914691236517206, 3): 3 x that wraps size_t to 2, and the 8 data bytes
  // passed the old size check (segfault).
  std::string header =
      "{'descr': '<f4', 'fortran_order': False, 'shape': (6148914691236517206, 3), }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string npy = std::string("\x93NUMPY\x01\x00", 8);
  npy += static_cast<char>(header.size());
  npy += '\0';
  npy += header + std::string(8, '\0');
  const std::string file = Tmp("huge.npy").string();
  WriteFileAtomic(file, npy);
  const RunResult r = RunRbpsim(PoseNet(kFixture + "/weights.pth", file, 5));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(file), std::string::npos) << r.output;
}

TEST(PoseNetCli, SelfReferencingCheckpointExitsTwo) {
  // d = {}; d["a"] = d inside a torch.save archive: pose-net used to hang.
  const std::string file = Tmp("cycle.pth").string();
  testing::WriteTorchArchive(file, std::string("\x80\x02}q\x00X\x01\x00\x00\x00\x61h\x00s.", 15));
  const RunResult r = RunRbpsim(PoseNet(file, kFixture + "/points_0.npy", 5));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(file), std::string::npos) << r.output;
}

// The "blas:" line of `rbpsim info`.
std::string InfoBlas() {
  const RunResult r = RunRbpsim("info");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const size_t at = r.output.find("blas: ");
  return at == std::string::npos ? r.output : r.output.substr(at, r.output.find('\n', at) - at);
}

TEST(InfoCli, ReportsTheBlasLoadedNotTheAlternativesLink) {
  const std::string blas = InfoBlas();
  EXPECT_NE(blas.find("openblas"), std::string::npos) << blas;
  // Point the loader at the reference BLAS and LAPACK: the alternatives link
  // still names OpenBLAS, but the process now runs on the reference library.
  const std::string lib = "/usr/lib/x86_64-linux-gnu";
  if (!fs::exists(lib + "/blas/libblas.so.3") || !fs::exists(lib + "/lapack/liblapack.so.3"))
    GTEST_SKIP() << "reference BLAS/LAPACK (libblas3, liblapack3) not installed";
  const fs::path dir = Tmp("refblas");
  fs::create_directories(dir);
  fs::remove(dir / "libblas.so.3");
  fs::remove(dir / "liblapack.so.3");
  fs::create_symlink(lib + "/blas/libblas.so.3", dir / "libblas.so.3");
  fs::create_symlink(lib + "/lapack/liblapack.so.3", dir / "liblapack.so.3");
  setenv("LD_LIBRARY_PATH", dir.c_str(), 1);
  const std::string reference = InfoBlas();
  unsetenv("LD_LIBRARY_PATH");
  EXPECT_NE(reference.find(lib + "/blas/libblas.so.3"), std::string::npos) << reference;
  EXPECT_EQ(reference.find("openblas"), std::string::npos) << reference;
}

}  // namespace
}  // namespace rbpsim::pose
