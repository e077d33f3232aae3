#include "coverage/conditions.h"

#include <gtest/gtest.h>

#include <map>

#include "coverage/suite_coverage.h"
#include "scene/suite.h"

namespace rbpsim::coverage {
namespace {

TEST(Classify, InsideBelowAboveAndGaps) {
  const std::vector<Interval> support = {{0.4, 0.9}, {1.0, 1.0}};
  EXPECT_EQ(Classify(support, {{0.5, 0.7}}), Support::kInside);
  EXPECT_EQ(Classify(support, {{1.0, 1.0}}), Support::kInside);
  EXPECT_EQ(Classify(support, {{0.1, 0.3}}), Support::kBelow);
  EXPECT_EQ(Classify(support, {{0.3, 1.2}}), Support::kAbove);  // both sides: the harder one
  EXPECT_EQ(Classify(support, {{0.85, 1.0}}), Support::kGap);
  EXPECT_EQ(Classify({{0.0, 0.5}, {0.5, 1.0}}, {{0.2, 0.8}}),
            Support::kInside);  // touching intervals
  EXPECT_EQ(Classify({{1.0, 1.0}}, {{1.0 + 1e-12, 1.0 + 1e-12}}), Support::kInside);
}

TEST(FactorCoverage, MergesEqualAsks) {
  FactorCoverage f{"noise_level", "x", {{1, 1}}, {}, ""};
  f.Add("a", {{1, 1}});
  f.Add("b", {{0, 0}});
  f.Add("c", {{1, 1}});
  ASSERT_EQ(f.cells.size(), 2u);
  EXPECT_EQ(f.cells[0].cells, (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(f.cells[1].status, Support::kBelow);
  EXPECT_EQ(f.Flagged(), 1);
}

// The shipped suites: robustness asks for conditions train.yaml never shows.
TEST(CompareConditions, FlagsRobustnessCellsOutsideTheTrainingSuite) {
  const scene::Suite train = scene::LoadSuite("scenes/train.yaml");
  const scene::Suite test = scene::LoadSuite("scenes/robustness.yaml");
  std::map<std::string, FactorCoverage> by_name;
  for (FactorCoverage& f : CompareConditions(train, test, shapes::DeformMode::kNonLinear))
    by_name.emplace(f.name, f);
  auto status = [&](const std::string& factor, const std::string& cell) {
    for (const FactorCell& c : by_name.at(factor).cells)
      for (const std::string& l : c.cells)
        if (l == cell) return c.status;
    ADD_FAILURE() << factor << ": no cell " << cell;
    return Support::kInside;
  };
  EXPECT_EQ(status("noise_level", "noise_level=0"), Support::kBelow);
  EXPECT_EQ(status("noise_level", "noise_level=1"), Support::kInside);
  EXPECT_EQ(status("noise_level", "noise_level=4"), Support::kAbove);
  EXPECT_EQ(status("visib_fract", "occlusion=none"), Support::kInside);
  EXPECT_EQ(status("visib_fract", "occlusion=0.5:0.7"), Support::kInside);
  EXPECT_EQ(status("visib_fract", "occlusion=0.1:0.3"), Support::kBelow);
  // Training opens laptops 105-135 deg, widened by A2 (+-20) to 85-155.
  EXPECT_EQ(status("lid_angle_deg", "lid_angle_deg=60:120"), Support::kBelow);
  EXPECT_EQ(status("lid_angle_deg", "lid_angle_deg=120:160"), Support::kAbove);
  EXPECT_EQ(status("lid_angle_deg", "noise_level=1"), Support::kInside);
  EXPECT_EQ(status("deform_strength.nonlinear", "deform_strength=1"), Support::kInside);
  EXPECT_EQ(status("deform_strength.nonlinear", "deform_strength=2"), Support::kAbove);
  EXPECT_EQ(status("family", "family=heldout"), Support::kAbove);
  EXPECT_EQ(status("camera_distance", "all cells"), Support::kInside);
  // Without shape augmentation any deformed test cell is outside the support.
  for (FactorCoverage& f : CompareConditions(train, test, shapes::DeformMode::kNone)) {
    if (f.name != "deform_strength.nonlinear") continue;
    for (const FactorCell& c : f.cells)
      if (c.ask[0].hi > 0) {
        EXPECT_EQ(c.status, Support::kAbove);
      }
  }
}

TEST(TestShapeGroups, MergeCellsThatAskForTheSameShapes) {
  const scene::Suite test = scene::LoadSuite("scenes/robustness.yaml");
  // Base (noise, occlusion, mask cells, family train, strength 0), held-out, strengths 1-3.
  const auto mug = TestShapeGroups(test, Category::kMug, {});
  ASSERT_EQ(mug.size(), 5u);
  EXPECT_EQ(mug[0].label, "family train");
  EXPECT_EQ(mug[1].label, "family heldout");
  EXPECT_EQ(mug[3].label, "family train, A1 strength 2");
  // Laptops also get one group per lid-angle cell.
  EXPECT_EQ(TestShapeGroups(test, Category::kLaptop, {}).size(), 8u);
}

}  // namespace
}  // namespace rbpsim::coverage
