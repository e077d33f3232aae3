#include "shapes/gltf_io.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "core/error.h"
#include "shapes/deform.h"
#include "shapes/generate.h"
#include "shapes/mesh_import.h"
#include "testing/temp_dir.h"

namespace rbpsim::shapes {
namespace {

using ::rbpsim::testing::FreshTempDir;

ShapeInstance Sample(Category c, uint64_t seed, DeformMode mode = DeformMode::kNonLinear) {
  Rng rng(seed);
  ShapeInstance inst = Generate(c, Family::kHeldOut, rng);
  return Deform(inst, SampleDeformation(c, mode, {}, rng));
}

TEST(Glb, RoundTripKeepsGeometryAndMetadata) {
  for (Category c : kAllCategories) {
    const ShapeInstance a = Sample(c, 17);
    const ShapeInstance b = DecodeGlb(EncodeGlb(a), "memory");
    SCOPED_TRACE(CategoryName(c));
    ASSERT_EQ(a.mesh.NumVertices(), b.mesh.NumVertices());
    float worst = 0;
    for (size_t i = 0; i < a.mesh.NumVertices(); ++i) {
      worst = std::max(worst, (a.mesh.vertices[i] - b.mesh.vertices[i]).norm());
    }
    EXPECT_LE(worst, 1e-6f);
    EXPECT_EQ(a.mesh.faces, b.mesh.faces);
    EXPECT_EQ(a.face_part, b.face_part);
    EXPECT_EQ(a.category, b.category);
    EXPECT_EQ(a.family, b.family);
    ASSERT_EQ(a.params.size(), b.params.size());
    for (size_t i = 0; i < a.params.size(); ++i) EXPECT_NEAR(a.params[i], b.params[i], 1e-12);
    EXPECT_NEAR(a.scale, b.scale, 1e-12);
    EXPECT_LT((a.size - b.size).norm(), 1e-12);
    EXPECT_EQ(a.deformation.kind, b.deformation.kind);
    EXPECT_NEAR(a.deformation.gamma_max, b.deformation.gamma_max, 1e-12);
    EXPECT_NEAR(a.deformation.lid_angle, b.deformation.lid_angle, 1e-12);
    EXPECT_LT((a.deformation.center - b.deformation.center).norm(), 1e-12);
    EXPECT_EQ(a.articulation.valid, b.articulation.valid);
    EXPECT_NEAR(a.articulation.opening_angle, b.articulation.opening_angle, 1e-12);
    EXPECT_LT((a.articulation.lid_corners[7] - b.articulation.lid_corners[7]).norm(), 1e-12);
  }
}

TEST(Glb, SameInstanceSameBytes) {
  EXPECT_EQ(EncodeGlb(Sample(Category::kMug, 3)), EncodeGlb(Sample(Category::kMug, 3)));
  EXPECT_NE(EncodeGlb(Sample(Category::kMug, 3)), EncodeGlb(Sample(Category::kMug, 4)));
}

TEST(Glb, AssimpReadsTheExportToo) {
  const fs::path dir = FreshTempDir("rbpsim_glb_assimp");
  const ShapeInstance a = Sample(Category::kCamera, 5);
  WriteGlb(dir / "camera.glb", a);
  const ImportedMesh m = ImportMesh(dir / "camera.glb");
  EXPECT_EQ(m.mesh.NumFaces(), a.mesh.NumFaces());
  EXPECT_NEAR(m.source_diag, 1.0, 1e-6);
  EXPECT_NEAR(m.mesh.SignedVolume(), a.mesh.SignedVolume(), 1e-6);
  fs::remove_all(dir);
}

TEST(Glb, BadFilesAreInputErrors) {
  const fs::path dir = FreshTempDir("rbpsim_glb_bad");
  EXPECT_THROW(ReadGlb(dir / "missing.glb"), InputError);
  WriteFileAtomic(dir / "garbage.glb", "not a glb at all");
  EXPECT_THROW(ReadGlb(dir / "garbage.glb"), InputError);
  std::string bytes = EncodeGlb(Sample(Category::kCan, 1));
  EXPECT_THROW(DecodeGlb(bytes.substr(0, bytes.size() / 2), "truncated"), InputError);
  // NaN vertices and empty meshes are rejected on reading.
  ShapeInstance nan = Sample(Category::kBowl, 2);
  nan.mesh.vertices[3].x() = std::nanf("");
  EXPECT_THROW(DecodeGlb(EncodeGlb(nan), "nan"), InputError);
  ShapeInstance empty = Sample(Category::kBowl, 2);
  empty.mesh.faces.clear();
  empty.face_part.clear();
  EXPECT_THROW(DecodeGlb(EncodeGlb(empty), "empty"), InputError);
  // A valid glTF without rbpsim metadata.
  EXPECT_THROW(ReadGlb(fs::path(RBPSIM_SOURCE_DIR) / "tests/shapes/data/two_tetra_nodes.gltf"),
               InputError);
  // An accessor count of 1537228672809129302 (x 12 bytes wraps to 8 mod 2^64):
  // the bounds check passed and reserve() threw std::length_error, exit 1
  // (fuzz/regression/glb/).
  try {
    ReadGlb(fs::path(RBPSIM_SOURCE_DIR) / "fuzz/regression/glb/accessor_count_wraps");
    ADD_FAILURE() << "read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("overruns its buffer"), std::string::npos) << e.what();
  }
  // Float indices (values up to 2e28): cast to int64_t they were undefined
  // behaviour (UBSan, fuzz_glb 10-minute run, issue 16).
  try {
    ReadGlb(fs::path(RBPSIM_SOURCE_DIR) / "fuzz/regression/glb/float_indices");
    ADD_FAILURE() << "read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("indices must be unsigned integers"), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

// Khronos validator through tools/validate_gltf.js; skipped without node or the module.
TEST(Glb, PassesTheKhronosValidator) {
  if (std::system("node --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "node not installed";
  const fs::path script = fs::path(RBPSIM_SOURCE_DIR) / "tools/validate_gltf.js";
  const fs::path dir = FreshTempDir("rbpsim_glb_validator");
  std::string files;
  for (Category c : kAllCategories) {
    for (DeformMode mode : {DeformMode::kNone, DeformMode::kNonLinear}) {
      const fs::path p =
          dir / (std::string(CategoryName(c)) + std::to_string(static_cast<int>(mode)) + ".glb");
      WriteGlb(p, Sample(c, 8, mode));
      files += " " + p.string();
    }
  }
  const fs::path log = dir / "report.txt";
  const int status =
      std::system(("node " + script.string() + files + " > " + log.string() + " 2>&1").c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const std::string report = ReadFile(log);
  fs::remove_all(dir);
  if (code == 3) GTEST_SKIP() << "gltf-validator not installed: " << report;
  EXPECT_EQ(code, 0) << report;
  // One line per file: "FILE: errors=E warnings=W infos=I hints=H ...". The
  // README promises 0 errors and 0 warnings for every file.
  std::istringstream lines(report);
  int files_checked = 0;
  for (std::string line; std::getline(lines, line);) {
    const size_t at = line.find(": errors=");
    if (at == std::string::npos) continue;
    ++files_checked;
    int errors = -1, warnings = -1;
    ASSERT_EQ(std::sscanf(line.c_str() + at, ": errors=%d warnings=%d", &errors, &warnings), 2)
        << line;
    EXPECT_EQ(errors, 0) << line;
    EXPECT_EQ(warnings, 0) << line;
  }
  EXPECT_EQ(files_checked, 2 * kNumCategories) << report;
  std::printf("%s", report.c_str());
}

}  // namespace
}  // namespace rbpsim::shapes
