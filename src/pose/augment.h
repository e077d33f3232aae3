#pragma once
// Training-time 3D augmentation of one object (torch-free): points, per-point
// NOCS, model points, pose and size change together, so every target the
// losses derive (DVPB, SPRV, NOCS correspondence, Chamfer) stays exact.
//
// [Reference] RBP-Pose (Zhang et al., ECCV 2022) Sec. 3.5 and Sec. 4
// "Implementation Details": Gaussian noise, rotational and translational
// perturbation, object scaling, and the non-linear shape augmentation A1
// (Eq. 7-8) / A2 (laptop lid); FS-Net's linear box scaling for ablation E6.
// Released-code order and probabilities: rbp_pose_reference.md §4. The shape
// deformations are the shapes module's (shapes::DeformPointCloud), the same
// point map that deforms meshes.
//
// Order: the shape augmentation (linear or A1/A2) first, while the laptop
// articulation still describes the sample's NOCS frame, then as the released
// data_augment: scaling → rigid → FS-Net box cage (bowl, mug) → noise.
// Differences from the released code, on purpose:
//  * the rigid perturbation rotates about the object centre t, not the camera
//    origin (which moves a 0.7 m distant object by up to 18 cm sideways);
//  * the shape augmentation is on (the released code has probability 0).

#include <cstdint>

#include "core/rng.h"
#include "pose/sample_source.h"
#include "shapes/deform.h"

namespace rbpsim::pose {

struct AugmentOptions {
  double p_scale = 0.3;  ///< per-axis bbox scaling (defor_3D_bb)
  double scale_lo = 0.8, scale_hi = 1.2;
  double p_rigid = 0.3;           ///< rotation + translation perturbation (defor_3D_rt)
  double rigid_angle_deg = 15.0;  ///< each Euler angle ~ U(-a, a)
  double rigid_shift_m = 0.05;    ///< each translation component ~ U(-d, d)
  double p_box_cage = 0.3;        ///< FS-Net box cage on bowl and mug (defor_3D_bc)
  double cage_lo = 0.8, cage_hi = 1.2;
  double p_noise = 0.2;  ///< Gaussian point noise (defor_3D_pc)
  double noise_sigma_m = 0.002;
  /// Shape augmentation: kNone (E5), kLinear (FS-Net, E6), kNonLinear (A1, A2 for laptops, E7).
  shapes::DeformMode shape = shapes::DeformMode::kNonLinear;
  double p_shape = 0.3;
  shapes::DeformationOptions deform;
  /// No augmentation at all (validation batches, overfitting tests).
  static AugmentOptions None();
  void Check() const;  ///< InputError on probabilities outside [0,1] or empty ranges
};

/// Augments `s` in place. Requires s.object.gt; s.object.nocs and s.model may
/// be empty (then only what is there changes).
void Augment(const AugmentOptions& options, TrainSample* s, Rng& rng);

/// Keeps n rows of points and NOCS (same indices): a random subset without
/// replacement when there are at least n points, else all of them plus draws
/// with replacement.
void ResamplePoints(TrainSample* s, int n, Rng& rng);

}  // namespace rbpsim::pose
