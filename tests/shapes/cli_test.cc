// Runs the rbpsim binary: exit codes for bad input (2, nothing written) and a
// complete, deterministic output for good input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>

#include "core/fs.h"
#include "shapes/gltf_io.h"
#include "shapes/priors.h"

namespace rbpsim::shapes {
namespace {

const fs::path kTmp = fs::temp_directory_path() / ("rbpsim_cli_" + std::to_string(::getpid()));

int RunRbpsim(const std::string& args) {
  const std::string cmd =
      std::string(RBPSIM_BIN) + " " + args + " > " + (kTmp / "log.txt").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override { fs::create_directories(kTmp); }
  void TearDown() override { fs::remove_all(kTmp); }
};

TEST_F(Cli, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = kTmp / "out";
  for (const std::string args :
       {"shapes --category toaster", "shapes --count -3", "shapes --family validation",
        "shapes --deform twist", "shapes --triangles 10", "shapes --a1-ranges nope"}) {
    EXPECT_EQ(RunRbpsim(args + " --out " + out.string()), 2)
        << args << ": " << ReadFile(kTmp / "log.txt");
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  EXPECT_EQ(RunRbpsim("shapes --count 1"), 2);  // --out is required
  EXPECT_EQ(RunRbpsim("priors --instances 0 --out " + out.string()), 2);
  EXPECT_FALSE(fs::exists(out));
  WriteFileAtomic(kTmp / "file", "x");  // parent is a file
  EXPECT_EQ(RunRbpsim("shapes --count 1 --category can --out " + (kTmp / "file" / "sub").string()),
            2);
  // An unrelated folder is never replaced.
  fs::create_directories(kTmp / "mine");
  WriteFileAtomic(kTmp / "mine" / "notes.txt", "keep");
  EXPECT_EQ(RunRbpsim("shapes --count 1 --category can --out " + (kTmp / "mine").string()), 2);
  EXPECT_EQ(RunRbpsim("priors --instances 1 --out " + (kTmp / "mine").string()), 2);
  EXPECT_EQ(ReadFile(kTmp / "mine" / "notes.txt"), "keep");
  // Nothing staged is left behind either.
  for (const auto& e : fs::directory_iterator(kTmp)) {
    EXPECT_EQ(e.path().filename().string().find("staging"), std::string::npos) << e.path();
  }
}

TEST_F(Cli, ShapesWritesEveryCategoryAndIsDeterministic) {
  for (const char* family : {"train", "heldout"}) {
    const fs::path a = kTmp / "a", b = kTmp / "b";
    const std::string args = std::string(
                                 "shapes --category all --count 2 --deform nonlinear --triangles "
                                 "2000 --seed 5 --family ") +
                             family;
    ASSERT_EQ(RunRbpsim(args + " --out " + a.string()), 0) << ReadFile(kTmp / "log.txt");
    ASSERT_EQ(RunRbpsim(args + " --out " + b.string()), 0);
    // Rerunning into an earlier output folder replaces it.
    ASSERT_EQ(RunRbpsim(args + " --out " + b.string()), 0);
    const auto manifest = nlohmann::json::parse(ReadFile(a / "manifest.json"));
    ASSERT_EQ(manifest["instances"].size(), 12u);
    std::set<std::string> categories;
    for (const auto& entry : manifest["instances"]) {
      const std::string file = entry["file"];
      categories.insert(entry["category"].get<std::string>());
      EXPECT_EQ(entry["family"], family);
      EXPECT_GT(entry["triangles"].get<int>(), 1000);
      EXPECT_GT(entry["scale_m"].get<double>(), 0.0);
      EXPECT_EQ(entry["deformation"]["kind"],
                entry["category"] == "laptop" ? "lid_rotation" : "nonlinear");
      const ShapeInstance inst = ReadGlb(a / file);
      EXPECT_EQ(inst.mesh.NumFaces(), entry["triangles"].get<size_t>());
      EXPECT_EQ(ReadFile(a / file), ReadFile(b / file)) << file;
    }
    EXPECT_EQ(categories.size(), 6u);
    EXPECT_EQ(ReadFile(a / "manifest.json"), ReadFile(b / "manifest.json"));
  }
}

TEST_F(Cli, PriorsBuildsALoadableFolder) {
  const fs::path out = kTmp / "priors";
  ASSERT_EQ(RunRbpsim("priors --instances 3 --points 64 --triangles 1000 --out " + out.string()), 0)
      << ReadFile(kTmp / "log.txt");
  const ShapePriors p = LoadPriors(out);
  EXPECT_EQ(p[Category::kLaptop].points.rows(), 64);
  EXPECT_TRUE(fs::exists(out / "README.md"));
}

}  // namespace
}  // namespace rbpsim::shapes
