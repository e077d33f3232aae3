// Runs the rbpsim binary: exit codes for bad input (2, nothing written) and a
// complete, deterministic output for good input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>

#ifdef RBPSIM_HAVE_SHAPES_PREVIEW
#include <opencv2/imgcodecs.hpp>
#endif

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

#ifdef RBPSIM_HAVE_SHAPES_PREVIEW
// Non-white pixels of a tile below its label strip (the top eighth).
int InkBelowLabel(const cv::Mat& sheet, int row, int col, int tile) {
  const cv::Mat roi =
      sheet(cv::Rect(col * tile + 1, row * tile + tile / 8, tile - 2, tile - tile / 8 - 1));
  int ink = 0;
  for (int v = 0; v < roi.rows; ++v) {
    for (int u = 0; u < roi.cols; ++u) {
      const cv::Vec3b& p = roi.at<cv::Vec3b>(v, u);
      ink += p[0] < 250 || p[1] < 250 || p[2] < 250;
    }
  }
  return ink;
}

TEST_F(Cli, PreviewWritesAContactSheetWithAnObjectPerTile) {
  // All categories: one row each, one column per instance.
  const fs::path all = kTmp / "all";
  ASSERT_EQ(RunRbpsim("shapes --category all --count 3 --triangles 2000 --deform nonlinear "
                      "--preview --preview-tile 96 --out " +
                      all.string()),
            0)
      << ReadFile(kTmp / "log.txt");
  cv::Mat sheet = cv::imread((all / "contact_sheet.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(sheet.empty());
  EXPECT_EQ(sheet.cols, 3 * 96);
  EXPECT_EQ(sheet.rows, 6 * 96);
  for (int row = 0; row < 6; ++row) {
    for (int col = 0; col < 3; ++col) {
      // An object covers a good part of its tile, and the white background the rest.
      const int ink = InkBelowLabel(sheet, row, col, 96);
      EXPECT_GT(ink, 96 * 96 / 20) << row << "," << col;
      EXPECT_LT(ink, 96 * 96 / 2) << row << "," << col;
    }
  }
  // Without --preview there is no sheet.
  ASSERT_EQ(RunRbpsim("shapes --category all --count 1 --triangles 2000 --out " + all.string()), 0);
  EXPECT_FALSE(fs::exists(all / "contact_sheet.png"));

  // One category: a near-square grid (5 instances -> 3 x 2, the last tile empty).
  const fs::path mug = kTmp / "mug";
  ASSERT_EQ(
      RunRbpsim("shapes --category mug --count 5 --triangles 2000 --preview --preview-tile 64 "
                "--out " +
                mug.string()),
      0)
      << ReadFile(kTmp / "log.txt");
  sheet = cv::imread((mug / "contact_sheet.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(sheet.empty());
  EXPECT_EQ(sheet.cols, 3 * 64);
  EXPECT_EQ(sheet.rows, 2 * 64);
  for (int i = 0; i < 5; ++i) EXPECT_GT(InkBelowLabel(sheet, i / 3, i % 3, 64), 64 * 64 / 20) << i;
  EXPECT_EQ(InkBelowLabel(sheet, 1, 2, 64), 0);
  // A bad tile size is bad input: exit code 2 and nothing written.
  EXPECT_EQ(RunRbpsim("shapes --category mug --count 1 --preview --preview-tile 8 --out " +
                      (kTmp / "bad").string()),
            2);
  EXPECT_FALSE(fs::exists(kTmp / "bad"));
}
#endif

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
