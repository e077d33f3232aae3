#include "eval/pose_error.h"

#include <algorithm>
#include <cmath>

namespace rbpsim::eval {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

Mat3d RemoveScale(const Mat3d& r) { return r / std::cbrt(r.determinant()); }

}  // namespace

bool UsesYSymmetry(Category category, bool handle_visible) {
  return IsYSymmetric(category) || (category == Category::kMug && !handle_visible);
}

double RotationErrorDeg(const Mat3d& pred, const Mat3d& gt, bool y_symmetric) {
  const Mat3d r1 = RemoveScale(pred), r2 = RemoveScale(gt);
  double cosine;
  if (y_symmetric) {
    const Vec3d y1 = r1.col(1), y2 = r2.col(1);
    cosine = y1.dot(y2) / (y1.norm() * y2.norm());
  } else {
    cosine = ((r1 * r2.transpose()).trace() - 1.0) / 2.0;
  }
  return std::acos(std::clamp(cosine, -1.0, 1.0)) * kRadToDeg;
}

double TranslationErrorCm(const Vec3d& pred, const Vec3d& gt) { return (pred - gt).norm() * 100.0; }

Vec3d RelativeSizeError(const Vec3d& pred, const Vec3d& gt) {
  return (pred - gt).cwiseAbs().cwiseQuotient(gt);
}

}  // namespace rbpsim::eval
