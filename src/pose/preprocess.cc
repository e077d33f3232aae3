#include "pose/preprocess.h"

#include <cmath>
#include <numeric>
#include <vector>

#include "core/error.h"

namespace rbpsim::pose {
namespace {

template <typename MaskFn>
PreprocessResult Run(const DepthImage& depth, const Camera& camera, MaskFn in_mask,
                     Category category, const PreprocessOptions& options, Rng& rng) {
  options.Check();
  PreprocessResult result;
  std::vector<float> xyz;
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!in_mask(u, v) || !(z > 0.0f) || !std::isfinite(z)) continue;
      const Vec3d p = camera.Backproject(u, v, z);
      xyz.insert(xyz.end(),
                 {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
    }
  }
  result.valid_pixels = static_cast<int>(xyz.size() / 3);
  result.sample.category = category;
  if (result.valid_pixels < options.min_points) {
    result.failure =
        fmt::format("too few points ({} < {})", result.valid_pixels, options.min_points);
    return result;
  }
  const Points3f all = Eigen::Map<const Points3f>(xyz.data(), result.valid_pixels, 3);
  result.sample.points = SamplePoints(all, options.num_points, rng);
  result.ok = true;
  return result;
}

}  // namespace

void PreprocessOptions::Check() const {
  if (num_points <= 0)
    ThrowInputError("preprocess: num_points must be positive, got {}", num_points);
  if (min_points <= 0)
    ThrowInputError("preprocess: min_points must be positive, got {}", min_points);
}

PreprocessResult Preprocess(const DepthImage& depth, const Camera& camera, const MaskImage& mask,
                            Category category, const PreprocessOptions& options, Rng& rng) {
  RBPSIM_CHECK(mask.width == depth.width && mask.height == depth.height);
  return Run(
      depth, camera, [&](int u, int v) { return mask.at(u, v) != 0; }, category, options, rng);
}

PreprocessResult Preprocess(const DepthImage& depth, const Camera& camera, const LabelImage& labels,
                            int instance, Category category, const PreprocessOptions& options,
                            Rng& rng) {
  RBPSIM_CHECK(labels.width == depth.width && labels.height == depth.height);
  auto result = Run(
      depth, camera, [&](int u, int v) { return labels.at(u, v) == instance; }, category, options,
      rng);
  result.sample.instance = instance;
  return result;
}

Points3f SamplePoints(const Points3f& points, int n, Rng& rng) {
  const int count = static_cast<int>(points.rows());
  RBPSIM_CHECK_GT(count, 0);
  Points3f out(n, 3);
  if (count >= n) {
    std::vector<int> idx(count);
    std::iota(idx.begin(), idx.end(), 0);
    for (int i = 0; i < n; ++i) {
      std::swap(idx[i], idx[rng.UniformInt(i, count - 1)]);
      out.row(i) = points.row(idx[i]);
    }
  } else {
    for (int i = 0; i < count; ++i) out.row(i) = points.row(i);
    for (int i = count; i < n; ++i) out.row(i) = points.row(rng.UniformInt(0, count - 1));
  }
  return out;
}

}  // namespace rbpsim::pose
