#include "scene/distance_transform.h"

#include <algorithm>
#include <cstdint>

#include "core/error.h"

namespace rbpsim::scene {
namespace {

constexpr float kInf = 1e20f;

// 1-D squared distance transform of f (n samples) into d: the lower envelope
// of the parabolas (q - p)^2 + f[p] over the non-empty cells p. v holds the
// envelope's cells, z the boundaries between them.
void Transform1D(const float* f, int n, float* d, std::vector<int>& v, std::vector<double>& z) {
  v.resize(n);
  z.resize(n + 1);
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] >= kInf) continue;
    double s = 0;
    while (k >= 0) {
      const int p = v[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s <= z[k]) {
        --k;
      } else {
        break;
      }
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -1e300 : s;
    z[k + 1] = 1e300;
  }
  if (k < 0) {
    for (int q = 0; q < n; ++q) d[q] = kInf;
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const int p = v[j];
    d[q] = static_cast<float>(double(q - p) * (q - p) + f[p]);
  }
}

// The column pass on a binary grid: each cell's squared distance to the
// nearest feature cell of its column, or kInf. That is what Transform1D gives
// on a column of 0 and kInf cells, whose parabolas are (q - p)^2 (the nearest
// p wins, and the float of the same integer square); here by one sweep down
// and one up, row after row, so that the loops vectorise.
void ColumnPass(const std::vector<uint8_t>& feature, int width, int height, float* grid) {
  constexpr int32_t kNone = 1 << 30;  // no feature in the column so far
  std::vector<int32_t> g(feature.size());
  if (height > 0)
    for (int x = 0; x < width; ++x) g[x] = feature[x] ? 0 : kNone;
  for (int y = 1; y < height; ++y) {
    const uint8_t* in = &feature[static_cast<size_t>(y) * width];
    int32_t* row = &g[static_cast<size_t>(y) * width];
    const int32_t* above = row - width;
    for (int x = 0; x < width; ++x) row[x] = in[x] ? 0 : std::min(above[x] + 1, kNone);
  }
  for (int y = height - 2; y >= 0; --y) {
    int32_t* row = &g[static_cast<size_t>(y) * width];
    const int32_t* below = row + width;
    for (int x = 0; x < width; ++x) row[x] = std::min(row[x], std::min(below[x] + 1, kNone));
  }
  for (size_t i = 0; i < g.size(); ++i) {
    grid[i] = g[i] >= kNone ? kInf : static_cast<float>(g[i] * g[i]);
  }
}

}  // namespace

std::vector<float> SquaredDistanceTransform(const std::vector<uint8_t>& feature, int width,
                                            int height) {
  RBPSIM_CHECK_EQ(feature.size(), static_cast<size_t>(width) * height);
  std::vector<float> grid(feature.size());
  ColumnPass(feature, width, height, grid.data());
  std::vector<float> f(width), d(width);
  std::vector<int> v;
  std::vector<double> z;
  for (int y = 0; y < height; ++y) {  // rows
    float* row = &grid[static_cast<size_t>(y) * width];
    for (int x = 0; x < width; ++x) f[x] = row[x];
    Transform1D(f.data(), width, d.data(), v, z);
    for (int x = 0; x < width; ++x) row[x] = d[x];
  }
  return grid;
}

}  // namespace rbpsim::scene
