#pragma once
// Point clouds from files: text (one "x y z" per line, '#' comments, commas
// allowed) or NumPy .npy ({N,3} float32/float64, C order). Metres, camera frame.

#include <cstdint>
#include <string>
#include <vector>

#include "core/types.h"

namespace rbpsim::pose {

/// A float array from a .npy file (float32 or float64 on disk), C order.
struct NpyArray {
  std::vector<int64_t> shape;
  std::vector<float> data;
};
/// Throws InputError naming the file on a bad or truncated file.
NpyArray LoadNpyArray(const std::string& path);

/// Throws InputError naming the file (and line) on a bad file.
Points3f LoadPointCloud(const std::string& path);
/// Writes {N,3} float32 .npy atomically.
void SaveNpy(const std::string& path, const Points3f& points);

}  // namespace rbpsim::pose
