#include "core/category.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace rbpsim {
namespace {

TEST(Category, OfficialOrderAndNames) {
  const char* names[] = {"bottle", "bowl", "camera", "can", "laptop", "mug"};
  for (int i = 0; i < kNumCategories; ++i) {
    EXPECT_EQ(CategoryId(kAllCategories[i]), i);
    EXPECT_EQ(CategoryName(kAllCategories[i]), names[i]);
    EXPECT_EQ(ParseCategory(names[i]), kAllCategories[i]);
  }
  EXPECT_EQ(ParseCategory("MUG"), Category::kMug);
  EXPECT_EQ(ParseCategory("2"), Category::kCamera);
}

TEST(Category, BadNamesThrow) {
  EXPECT_THROW(ParseCategory("cup"), InputError);
  EXPECT_THROW(ParseCategory("6"), InputError);
  EXPECT_THROW(ParseCategory("-1"), InputError);
  EXPECT_THROW(ParseCategory(""), InputError);
  EXPECT_THROW(CategoryFromId(7), InputError);
}

TEST(Category, SymmetryCodesFollowTheOfficialCode) {
  EXPECT_EQ(SymmetryCode(Category::kBottle), (std::array<int, 4>{1, 1, 0, 1}));
  EXPECT_EQ(SymmetryCode(Category::kCan), (std::array<int, 4>{1, 1, 1, 1}));
  EXPECT_EQ(SymmetryCode(Category::kCamera), (std::array<int, 4>{0, 0, 0, 0}));
  EXPECT_EQ(SymmetryCode(Category::kMug), (std::array<int, 4>{0, 1, 0, 0}));
  EXPECT_TRUE(IsYSymmetric(Category::kBowl));
  EXPECT_FALSE(IsYSymmetric(Category::kLaptop));
}

TEST(Category, MeanSizesInMetres) {
  EXPECT_NEAR(MeanSizeReal(Category::kBottle).y(), 0.220, 1e-12);
  EXPECT_NEAR(MeanSizeReal(Category::kLaptop).x(), 0.346, 1e-12);
}

}  // namespace
}  // namespace rbpsim
