#pragma once
// `torchscript:PATH`: a user's own PyTorch model, exported with
// torch.jit.trace or torch.jit.script and saved with torch.jit.save, as a
// PoseEstimator. Torch-free header (PImpl); only torchscript_estimator.cc
// includes torch.
//
// The contract (README "Your own estimator"), one call per object:
//   forward(points: Tensor, category: Tensor, prior: Tensor) -> (R, t, s[, score])
//   points    float32 [N, 3]  observed points of the object, metres, camera frame
//                             (x right, y down, z forward), N >= 1 varies per object
//   category  int64 []        0-based NOCS id: bottle 0, bowl 1, camera 2, can 3,
//                             laptop 4, mug 5
//   prior     float32 [M, 3]  the category's mean shape, centred NOCS coordinates
//                             (unitless, box diagonal 1), assets/priors/mean_points.npy
//   R         [3, 3]          camera_from_object rotation: p_cam = R p_obj + t
//                             (columns are the object's NOCS axes in the camera frame)
//   t         [3]             metres, the centre of the object's NOCS box in the camera frame
//   s         [3]             metres, full extents of the tight box along the object's x, y, z
//   score     [] (optional)   ranking confidence for AP (default 1)
// Outputs may be float32 or float64. A non-finite output means "no estimate"
// (the record fails with "non-finite estimate"); a wrong arity, shape or dtype,
// an R that is not a rotation (|R^T R - I| > 1e-3 or det < 0), or an exception
// inside the model stops the run with an InputError naming the file and the object.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/category.h"
#include "core/object_sample.h"

namespace rbpsim::pose {

struct TorchscriptOptions {
  std::string path;  ///< the torch.jit.save file
  /// Per category (CategoryId order): {M,3} centred NOCS prior points.
  std::array<Points3f, kNumCategories> priors;
  int threads = 0;  ///< LibTorch intra-op threads; 0 = leave as is
};

class TorchscriptEstimator : public PoseEstimator {
 public:
  /// Throws InputError naming the file when it is missing or not a TorchScript archive.
  explicit TorchscriptEstimator(const TorchscriptOptions& options);
  ~TorchscriptEstimator() override;
  std::string Name() const override;  ///< "torchscript:<path>"
  std::vector<PoseEstimate> Estimate(const std::vector<ObjectSample>& batch) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rbpsim::pose
