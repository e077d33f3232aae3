#include "baselines/icp.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "baselines/kd_tree.h"
#include "core/error.h"

namespace rbpsim::baselines {

struct IcpEstimator::Model {
  Points3f points;  // metric model points (prior * diagonal of the mean size)
  Vec3d mean_size;
  std::unique_ptr<KdTree> tree;
};

namespace {

struct Fit {
  Mat3d R = Mat3d::Identity();
  Vec3d t = Vec3d::Zero();
  double scale = 1.0;  // relative to the mean size
  double mse = std::numeric_limits<double>::infinity();
};

// Strided subsample of at most `count` rows, as doubles {3,n}.
Eigen::Matrix3Xd Subsample(const Points3f& points, int count) {
  const int n = static_cast<int>(points.rows());
  const int stride = std::max(1, (n + count - 1) / count);
  Eigen::Matrix3Xd out(3, (n + stride - 1) / stride);
  for (int i = 0, k = 0; i < n; i += stride, ++k)
    out.col(k) = points.row(i).transpose().cast<double>();
  return out;
}

// Point-to-point ICP with a similarity alignment step (Umeyama), from `fit`.
Fit Refine(const Eigen::Matrix3Xd& observed, const Points3f& model, const KdTree& tree, Fit fit,
           int iterations, const IcpOptions& options) {
  const int n = static_cast<int>(observed.cols());
  const int kept = std::max(3, static_cast<int>(std::lround(options.inlier_fraction * n)));
  Eigen::Matrix3Xd matched(3, n), src(3, kept), dst(3, kept);
  std::vector<std::pair<float, int>> distances(n);
  double previous = std::numeric_limits<double>::infinity();
  for (int iter = 0; iter < iterations; ++iter) {
    // Correspondences: each observed point to its nearest model point; the
    // farthest (1 - inlier_fraction) are dropped (mask bleed, sensor outliers).
    const Mat3d to_model = fit.R.transpose() / fit.scale;
    for (int i = 0; i < n; ++i) {
      const Vec3f q = (to_model * (observed.col(i) - fit.t)).cast<float>();
      float d2;
      matched.col(i) = model.row(tree.Nearest(q, &d2)).transpose().cast<double>();
      distances[i] = {d2, i};
    }
    std::nth_element(distances.begin(), distances.begin() + (kept - 1), distances.end());
    for (int k = 0; k < kept; ++k) {
      src.col(k) = matched.col(distances[k].second);
      dst.col(k) = observed.col(distances[k].second);
    }
    // Similarity that maps model points onto the observed ones.
    const Mat4d T = Eigen::umeyama(src, dst, true);
    Mat3d sR = T.topLeftCorner<3, 3>();
    double scale = std::cbrt(sR.determinant());
    fit.R = sR / scale;
    scale = std::clamp(scale, options.min_scale, options.max_scale);
    fit.scale = scale;
    fit.t = dst.rowwise().mean() - scale * fit.R * src.rowwise().mean();
    const double mse =
        ((scale * fit.R * src).colwise() + fit.t - dst).colwise().squaredNorm().mean();
    fit.mse = mse;
    if (std::isfinite(previous) && previous - mse <= options.tolerance * previous) break;
    previous = mse;
  }
  return fit;
}

// How well a fit explains what is seen, both ways: the trimmed observed -> model
// residual of the fit, plus, for the model points on the camera-facing half
// (a visibility proxy), the squared distance to the nearest observed point,
// truncated at `truncation_m` so parts hidden by occluders cost a bounded amount.
// A fit that covers the observation but puts model surface where nothing was
// seen (a can on its side, a flipped laptop) pays for it.
double SelectionCost(const Fit& fit, const Points3f& model, const KdTree& observed_tree,
                     double truncation_m, double weight) {
  if (weight == 0.0) return fit.mse;
  const Vec3d view = fit.t.normalized();
  double sum = 0.0;
  int count = 0;
  for (Eigen::Index i = 0; i < model.rows(); i += 4) {
    const Vec3d p = fit.scale * (fit.R * model.row(i).transpose().cast<double>()) + fit.t;
    if ((p - fit.t).dot(view) > 0) continue;  // back half
    float d2;
    observed_tree.Nearest(p.cast<float>(), &d2);
    sum += std::min<double>(d2, truncation_m * truncation_m);
    ++count;
  }
  return fit.mse + weight * (count ? sum / count : 0.0);
}

}  // namespace

void IcpOptions::Check() const {
  if (min_points < 3) ThrowInputError("icp: min_points must be >= 3 (got {})", min_points);
  if (max_points < min_points || coarse_points < 3)
    ThrowInputError("icp: need max_points >= min_points and coarse_points >= 3");
  if (coarse_iterations < 1 || max_iterations < 1 || refine_top < 1)
    ThrowInputError("icp: iteration counts and refine_top must be >= 1");
  if (!(tolerance >= 0) || !(min_scale > 0) || !(max_scale >= min_scale))
    ThrowInputError("icp: need tolerance >= 0 and 0 < min_scale <= max_scale");
  if (!(inlier_fraction > 0 && inlier_fraction <= 1) || !(truncation_m > 0) ||
      !(visibility_weight >= 0))
    ThrowInputError("icp: need 0 < inlier_fraction <= 1, truncation_m > 0, visibility_weight >= 0");
}

std::vector<Mat3d> CubeRotations() {
  // Signed permutation matrices with determinant +1.
  std::vector<Mat3d> out;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms)
    for (int signs = 0; signs < 8; ++signs) {
      Mat3d m = Mat3d::Zero();
      for (int r = 0; r < 3; ++r) m(r, p[r]) = (signs >> r & 1) ? -1.0 : 1.0;
      if (m.determinant() > 0) out.push_back(m);
    }
  std::stable_partition(out.begin(), out.end(), [](const Mat3d& m) { return m.isIdentity(); });
  return out;
}

IcpEstimator::IcpEstimator(const std::array<IcpCategoryModel, kNumCategories>& models,
                           const IcpOptions& options)
    : options_(options) {
  options_.Check();
  for (int c = 0; c < kNumCategories; ++c) {
    const IcpCategoryModel& in = models[c];
    const std::string_view name = CategoryName(CategoryFromId(c));
    if (in.nocs_points.rows() < 3 || !in.nocs_points.allFinite())
      ThrowInputError("icp: the {} prior needs >= 3 finite points (got {})", name,
                      in.nocs_points.rows());
    if (!(in.mean_size.array() > 0).all())
      ThrowInputError("icp: the {} mean size must be positive", name);
    auto model = std::make_unique<Model>();
    // NOCS frame has diagonal 1: metric = nocs * |mean size|.
    model->points = in.nocs_points * static_cast<float>(in.mean_size.norm());
    model->mean_size = in.mean_size;
    model->tree = std::make_unique<KdTree>(model->points);
    models_[c] = std::move(model);
  }
}

IcpEstimator::~IcpEstimator() = default;

std::vector<PoseEstimate> IcpEstimator::Estimate(const std::vector<ObjectSample>& batch) {
  std::vector<PoseEstimate> out;
  out.reserve(batch.size());
  for (const ObjectSample& sample : batch) out.push_back(EstimateOne(sample));
  return out;
}

PoseEstimate IcpEstimator::EstimateOne(const ObjectSample& sample) const {
  PoseEstimate e;
  const int n = static_cast<int>(sample.points.rows());
  if (n < options_.min_points) {
    e.failure = fmt::format("too few points ({} < {})", n, options_.min_points);
    return e;
  }
  if (!sample.points.allFinite()) {
    e.failure = "non-finite input points";
    return e;
  }
  const Model& model = *models_[CategoryId(sample.category)];
  const Eigen::Matrix3Xd fine = Subsample(sample.points, options_.max_points);
  const Eigen::Matrix3Xd coarse = Subsample(sample.points, options_.coarse_points);
  // The visible surface lies in front of the centre: start a quarter of the
  // object's diagonal behind the centroid, along the viewing ray.
  const Vec3d centroid = fine.rowwise().mean();
  const Vec3d start = centroid + 0.25 * model.mean_size.norm() * centroid.normalized();

  std::vector<Fit> fits;
  for (const Mat3d& R0 : CubeRotations()) {
    Fit init;
    init.R = R0;
    init.t = start;
    fits.push_back(
        Refine(coarse, model.points, *model.tree, init, options_.coarse_iterations, options_));
  }
  Points3f observed_points = fine.transpose().cast<float>();
  const KdTree observed_tree(observed_points);
  std::vector<double> cost(fits.size());
  for (size_t k = 0; k < fits.size(); ++k)
    cost[k] = SelectionCost(fits[k], model.points, observed_tree, options_.truncation_m,
                            options_.visibility_weight);
  std::vector<int> order(fits.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cost[a] < cost[b]; });
  Fit best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int k = 0; k < std::min<int>(options_.refine_top, fits.size()); ++k) {
    const Fit refined =
        Refine(fine, model.points, *model.tree, fits[order[k]], options_.max_iterations, options_);
    const double c = SelectionCost(refined, model.points, observed_tree, options_.truncation_m,
                                   options_.visibility_weight);
    if (c < best_cost) {
      best = refined;
      best_cost = c;
    }
  }
  if (!std::isfinite(best.mse)) {
    e.failure = "icp did not converge";
    return e;
  }
  e.ok = true;
  e.box.camera_from_object = Pose::FromRt(best.R, best.t);
  e.box.size = model.mean_size * best.scale;
  e.score = 1.0 / (1.0 + 100.0 * std::sqrt(best.mse));
  return e;
}

}  // namespace rbpsim::baselines
