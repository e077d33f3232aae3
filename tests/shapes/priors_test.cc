#include "shapes/priors.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "testing/temp_dir.h"

namespace rbpsim::shapes {
namespace {

using ::rbpsim::testing::FreshTempDir;

PriorBuildOptions Small() {
  PriorBuildOptions o;
  o.instances_per_category = 12;
  o.num_points = 256;
  o.target_triangles = 2000;
  return o;
}

void ExpectInNocs(const Points3f& p) {
  const Eigen::RowVector3f lo = p.colwise().minCoeff(), hi = p.colwise().maxCoeff();
  EXPECT_LE(p.cwiseAbs().maxCoeff(), 0.5f + 1e-5f);
  // Farthest-point samples reach close to the mean shape's bbox: diagonal near 1.
  EXPECT_NEAR((hi - lo).norm(), 1.0f, 0.05f);
  EXPECT_LT((0.5f * (lo + hi)).norm(), 0.03f);
}

TEST(Priors, BuildSaveLoadRoundTrip) {
  const ShapePriors a = BuildPriors(Small());
  const fs::path dir = FreshTempDir("rbpsim_priors");
  SavePriors(a, dir);
  const ShapePriors b = LoadPriors(dir);
  for (Category c : kAllCategories) {
    SCOPED_TRACE(CategoryName(c));
    ASSERT_EQ(b[c].points.rows(), 256);
    EXPECT_EQ(a[c].points, b[c].points);
    EXPECT_LT((a[c].mean_size - b[c].mean_size).norm(), 1e-12);
    ExpectInNocs(a[c].points);
    // Mean sizes come from scales sampled around the REAL mean diagonal.
    EXPECT_NEAR(a[c].mean_size.norm() / MeanSizeReal(c).norm(), 1.0, 0.1);
    // Points spread out: minimum pairwise distance is not tiny.
    float nearest = 1e9f;
    for (int i = 0; i < 64; ++i) {
      for (int j = 0; j < a[c].points.rows(); ++j) {
        if (i != j) nearest = std::min(nearest, (a[c].points.row(i) - a[c].points.row(j)).norm());
      }
    }
    EXPECT_GT(nearest, 0.01f);
  }
  EXPECT_EQ(b.build.instances_per_category, 12);
  fs::remove_all(dir);
}

TEST(Priors, Deterministic) {
  EXPECT_EQ(BuildPriors(Small())[Category::kMug].points,
            BuildPriors(Small())[Category::kMug].points);
}

// The mug prior keeps its handle toward +x: the +x end of the bbox is the
// thin handle (|z| small), the -x end is the round cup wall (|z| large).
TEST(Priors, MugPriorHasItsHandleTowardPlusX) {
  const ShapePriors priors = BuildPriors(Small());
  const Points3f& p = priors[Category::kMug].points;
  const float x_lo = p.col(0).minCoeff(), x_hi = p.col(0).maxCoeff();
  float z_near_hi = 0, z_near_lo = 0;
  for (int i = 0; i < p.rows(); ++i) {
    if (p(i, 0) > x_hi - 0.05f) z_near_hi = std::max(z_near_hi, std::abs(p(i, 2)));
    if (p(i, 0) < x_lo + 0.05f) z_near_lo = std::max(z_near_lo, std::abs(p(i, 2)));
  }
  EXPECT_LT(z_near_hi, 0.07f);
  EXPECT_GT(z_near_lo, 0.1f);
}

TEST(Priors, CommittedAssetsLoad) {
  const ShapePriors p = LoadPriors(fs::path(RBPSIM_SOURCE_DIR) / "assets/priors");
  for (Category c : kAllCategories) {
    EXPECT_EQ(p[c].points.rows(), 1024);
    ExpectInNocs(p[c].points);
  }
}

// The committed priors must be what the generator builds today; when a
// generator changes, rebuild them with `rbpsim priors --out assets/priors`.
TEST(Priors, CommittedAssetsMatchTheGenerator) {
  const ShapePriors committed = LoadPriors(fs::path(RBPSIM_SOURCE_DIR) / "assets/priors");
  const ShapePriors rebuilt = BuildPriors();
  for (Category c : kAllCategories) {
    EXPECT_LT((committed[c].points - rebuilt[c].points).cwiseAbs().maxCoeff(), 1e-6f)
        << CategoryName(c) << ": assets/priors is stale, run `rbpsim priors --out assets/priors`";
    EXPECT_LT((committed[c].mean_size - rebuilt[c].mean_size).cwiseAbs().maxCoeff(), 1e-9)
        << CategoryName(c);
  }
}

TEST(Priors, BadFoldersAreInputErrors) {
  const fs::path dir = FreshTempDir("rbpsim_priors_bad");
  EXPECT_THROW(LoadPriors(dir), InputError);
  SavePriors(BuildPriors(Small()), dir);
  const std::string npy = ReadFile(dir / "mean_points.npy");
  WriteFileAtomic(dir / "mean_points.npy", npy.substr(0, npy.size() - 4));
  EXPECT_THROW(LoadPriors(dir), InputError);
  WriteFileAtomic(dir / "mean_sizes.json", "{\"format\": \"rbpsim-priors\"}");
  EXPECT_THROW(LoadPriors(dir), InputError);
  WriteFileAtomic(dir / "mean_sizes.json", "not json");
  EXPECT_THROW(LoadPriors(dir), InputError);
  PriorBuildOptions bad;
  bad.instances_per_category = 0;
  EXPECT_THROW(BuildPriors(bad), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rbpsim::shapes
