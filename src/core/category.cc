#include "core/category.h"

#include <algorithm>
#include <cctype>
#include <charconv>

#include "core/error.h"

namespace rbpsim {
namespace {

constexpr std::array<std::string_view, kNumCategories> kNames = {"bottle", "bowl",   "camera",
                                                                 "can",    "laptop", "mug"};

}  // namespace

std::string_view CategoryName(Category c) {
  const int id = CategoryId(c);
  RBPSIM_CHECK(id >= 0 && id < kNumCategories);
  return kNames[id];
}

Category CategoryFromId(int id) {
  if (id < 0 || id >= kNumCategories) {
    ThrowInputError(
        "category id {} out of range (expected 0-5: bottle, bowl, camera, can, laptop, mug)", id);
  }
  return static_cast<Category>(id);
}

Category ParseCategory(std::string_view text) {
  std::string lower(text);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  for (int i = 0; i < kNumCategories; ++i) {
    if (lower == kNames[i]) return static_cast<Category>(i);
  }
  int id = -1;
  const auto [end, ec] = std::from_chars(lower.data(), lower.data() + lower.size(), id);
  if (ec == std::errc() && end == lower.data() + lower.size() && id >= 0 && id < kNumCategories) {
    return static_cast<Category>(id);
  }
  ThrowInputError(
      "unknown category \"{}\" (expected one of bottle, bowl, camera, can, laptop, mug or 0-5)",
      text);
}

std::array<int, 4> SymmetryCode(Category c) {
  switch (c) {
    case Category::kBottle:
    case Category::kBowl:
      return {1, 1, 0, 1};
    case Category::kCan:
      return {1, 1, 1, 1};
    case Category::kCamera:
      return {0, 0, 0, 0};
    case Category::kLaptop:
    case Category::kMug:
      return {0, 1, 0, 0};
  }
  RBPSIM_CHECK(false);
}

bool IsYSymmetric(Category c) { return SymmetryCode(c)[0] == 1; }

Vec3d MeanSizeReal(Category c) {
  // Millimetres, x/y/z, from the official code's REAL mean sizes.
  static const std::array<Vec3d, kNumCategories> kMeanMm = {
      Vec3d(87, 220, 89), Vec3d(165, 80, 165),  Vec3d(88, 128, 156),
      Vec3d(68, 146, 72), Vec3d(346, 200, 335), Vec3d(146, 83, 114)};
  return kMeanMm[CategoryId(c)] / 1000.0;
}

}  // namespace rbpsim
