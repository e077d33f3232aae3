#pragma once
// The six NOCS categories in the official order (ids 0-5), their symmetry and
// mean sizes. File formats that are 1-based (NOCS cls_id, BOP obj_id) convert
// at the writer, never here.

#include <array>
#include <string>
#include <string_view>

#include "core/types.h"

namespace rbpsim {

enum class Category : int { kBottle = 0, kBowl = 1, kCamera = 2, kCan = 3, kLaptop = 4, kMug = 5 };

inline constexpr int kNumCategories = 6;
inline constexpr std::array<Category, kNumCategories> kAllCategories = {
    Category::kBottle, Category::kBowl,   Category::kCamera,
    Category::kCan,    Category::kLaptop, Category::kMug};

/// Lower-case name: "bottle", "bowl", "camera", "can", "laptop", "mug".
std::string_view CategoryName(Category c);
/// Parses a name (case-insensitive) or a decimal id 0-5; throws InputError
/// naming the accepted values otherwise.
Category ParseCategory(std::string_view text);
inline int CategoryId(Category c) { return static_cast<int>(c); }
/// Throws InputError unless 0 <= id < 6.
Category CategoryFromId(int id);

/// Official RBP-Pose symmetry code [axis-y, xy, xz, yz] (rbp_pose_reference.md §2).
/// Bottle and bowl {1,1,0,1}, can {1,1,1,1}, camera {0,0,0,0}, laptop and mug {0,1,0,0}.
std::array<int, 4> SymmetryCode(Category c);

/// True for bottle, bowl and can: continuous symmetry about the y axis. A mug
/// whose handle is invisible is treated the same way by metrics and losses,
/// which take handle visibility as a separate argument.
bool IsYSymmetric(Category c);

/// Official REAL275 mean size (x, y, z) in metres (rbp_pose_reference.md §3).
Vec3d MeanSizeReal(Category c);

}  // namespace rbpsim
