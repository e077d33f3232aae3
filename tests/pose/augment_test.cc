// Training augmentation (pose/augment.h): every augmentation keeps the
// points, their NOCS, the pose and the model consistent.

#include "pose/augment.h"

#include <gtest/gtest.h>

#include "core/category.h"
#include "core/rng.h"
#include "testing/matchers.h"
#include "testing/train_samples.h"

namespace rbpsim::pose {
namespace {

using testing::BoxSample;
using testing::EigenNear;

TEST(Augment, KeepsPointsNocsAndPoseConsistent) {
  // Without noise, every augmentation keeps P = R (|s| (nocs − 0.5)) + t, NOCS
  // inside the unit cube and the model points inside the new box.
  Rng rng(21);
  for (shapes::DeformMode mode : {shapes::DeformMode::kLinear, shapes::DeformMode::kNonLinear}) {
    for (Category c : kAllCategories) {
      if (c == Category::kLaptop && mode == shapes::DeformMode::kNonLinear)
        continue;  // A2 needs an articulation
      for (int trial = 0; trial < 4; ++trial) {
        TrainSample s = BoxSample(c, 100, rng);
        AugmentOptions o;
        o.p_scale = o.p_rigid = o.p_box_cage = o.p_shape = 1.0;
        o.p_noise = 0.0;
        o.shape = mode;
        const Vec3d size0 = s.object.gt->size;
        Augment(o, &s, rng);
        const Box9D& box = *s.object.gt;
        EXPECT_GT((box.size - size0).norm(), 1e-4);
        const double scale = box.size.norm();
        for (int i = 0; i < 100; ++i) {
          const Vec3d n = s.object.nocs.row(i).cast<double>().transpose() - Vec3d::Constant(0.5);
          const Vec3d p = s.object.points.row(i).cast<double>().transpose();
          EXPECT_THAT(box.camera_from_object * (scale * n), EigenNear(p, 1e-5))
              << CategoryName(c) << " point " << i;
          EXPECT_TRUE((n.cwiseAbs().array() <= 0.5 * box.size.array() / scale + 1e-5).all())
              << CategoryName(c);
        }
        for (int i = 0; i < s.model.rows(); ++i) {
          const Vec3d m = s.model.row(i).cast<double>().transpose();
          EXPECT_TRUE((m.cwiseAbs().array() <= 0.5 * box.size.array() / scale + 1e-5).all())
              << CategoryName(c);
        }
      }
    }
  }
}

}  // namespace
}  // namespace rbpsim::pose
