#include "scene/distance_transform.h"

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

}  // namespace

std::vector<float> SquaredDistanceTransform(const std::vector<uint8_t>& feature, int width,
                                            int height) {
  RBPSIM_CHECK_EQ(feature.size(), static_cast<size_t>(width) * height);
  std::vector<float> grid(feature.size());
  for (size_t i = 0; i < feature.size(); ++i) grid[i] = feature[i] ? 0.0f : kInf;
  std::vector<float> f(std::max(width, height)), d(std::max(width, height));
  std::vector<int> v;
  std::vector<double> z;
  for (int x = 0; x < width; ++x) {  // columns
    for (int y = 0; y < height; ++y) f[y] = grid[static_cast<size_t>(y) * width + x];
    Transform1D(f.data(), height, d.data(), v, z);
    for (int y = 0; y < height; ++y) grid[static_cast<size_t>(y) * width + x] = d[y];
  }
  for (int y = 0; y < height; ++y) {  // rows
    float* row = &grid[static_cast<size_t>(y) * width];
    for (int x = 0; x < width; ++x) f[x] = row[x];
    Transform1D(f.data(), width, d.data(), v, z);
    for (int x = 0; x < width; ++x) row[x] = d[x];
  }
  return grid;
}

}  // namespace rbpsim::scene
