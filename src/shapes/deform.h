#pragma once
// Shape deformations for meshes and, through the same point map, for point
// clouds with NOCS coordinates and sizes (training-time augmentation).
//
// [Reference] Zhang et al., "RBP-Pose", ECCV 2022, Sec. 3.5, Eq. 7-8 (A1, A2);
// Di et al., "FS-Net", CVPR 2021 (linear box scaling). Released-code facts:
// shared/design/rbp_pose_reference.md §4.
//
// All maps act on centred coordinates p of the UNdeformed NOCS frame, with
// e = the undeformed bbox extents (NOCS units, |e| = 1):
//  * A1 / linear (axis a; y for bottle, bowl, can, mug, laptop; x for camera):
//      P* = p_a / e_a in [-1/2, 1/2]
//      S(P*) = gamma_min + 4 (gamma_max - gamma_min) P*^2            (Eq. 7)
//      p'_a = S(P*) p_a,  p'_b = gamma_b p_b for the two other axes    (Eq. 8)
//    Linear FS-Net scaling is the special case gamma_min = gamma_max.
//  * A2 (laptop): lid points rotate by `lid_angle` about the hinge axis
//    (parallel to z through Articulation::hinge); base points stay put.
// Then the result is renormalized (new tight bbox centred, diagonal 1:
// p_new = (p' - center) / diag, recorded in DeformationRecord) and the metric
// size recomputed as (new extents before renormalization) * old scale, so
// undeformed parts keep their metric size.

#include <string_view>
#include <vector>

#include "core/category.h"
#include "core/rng.h"
#include "shapes/shape_instance.h"

namespace rbpsim::shapes {

/// What a user asks for; kNonLinear means A1, or A2 for laptops.
enum class DeformMode { kNone, kLinear, kNonLinear };
DeformMode ParseDeformMode(std::string_view text);  ///< none | linear | nonlinear

/// Sampling ranges of A1: the paper's (Sec. 4) or the released code's
/// (`deform_non_linear`: r_max ~ U(1.1, 1.3), r_min ~ U(0.7, 0.9), the other
/// axes untouched).
enum class A1Ranges { kPaper, kReleasedCode };

struct DeformationOptions {
  A1Ranges a1_ranges = A1Ranges::kPaper;
  double gamma_max_lo = 1.0, gamma_max_hi = 1.3;  ///< paper ranges (used with kPaper)
  double gamma_min_lo = 0.7, gamma_min_hi = 1.0;
  double gamma_lo = 0.8, gamma_hi = 1.2;
  /// Linear (FS-Net, released `defor_3D_bb`): per-axis factor ~ U(lo, hi);
  /// for y-symmetric categories x and z share their mean.
  double linear_lo = 0.8, linear_hi = 1.2;
  /// A2: lid rotation ~ U(-max, max) degrees, clamped so that the opening
  /// angle stays in [min_opening, max_opening] degrees (a subset of [0, 180]).
  double lid_delta_max_deg = 20.0;
  double min_opening_deg = 20.0, max_opening_deg = 175.0;
  void Check() const;  ///< InputError on empty or invalid ranges
};

/// The A1 axis of a category: 0 (x) for camera, 1 (y) otherwise.
int A1Axis(Category c);

/// Eq. 7: S(P*) = gamma_min + 4 (gamma_max - gamma_min) P*^2.
double A1Scale(double gamma_min, double gamma_max, double p_star);

/// Samples a deformation (center/diag are filled when it is applied).
DeformationRecord SampleDeformation(Category c, DeformMode mode, const DeformationOptions& options,
                                    Rng& rng);

/// Throws InputError for a record that cannot be applied (gammas <= 0, A1 not
/// monotone (3 gamma_max <= 2 gamma_min), bad axis, non-finite values).
void CheckDeformation(const DeformationRecord& d);

/// The point map before renormalization. `p`: centred NOCS coordinates of
/// the undeformed shape; `extents`: its bbox extents; `is_lid` (A2 only).
Vec3d DeformPoint(const DeformationRecord& d, const Vec3d& extents, const Articulation& art,
                  const Vec3d& p, bool is_lid);

/// Mesh path: deforms the instance's mesh, renormalizes, recomputes size and
/// scale, updates the articulation, and stores the applied record (A2's angle
/// after clamping, center, diag). A2 needs a laptop (valid articulation);
/// a kNone record returns the instance unchanged.
ShapeInstance Deform(const ShapeInstance& instance, const DeformationRecord& d,
                     const DeformationOptions& options = {});

/// Point-cloud path, same map. Object-frame data of ONE object:
/// \param points {N,3} metres, centred object (NOCS) frame, i.e. R^T (P - t); updated.
/// \param nocs   {N,3} NOCS coordinates in [0,1]^3, or empty; updated.
/// \param size   metric bbox size of the whole object (m); updated.
/// \param art    laptop articulation (required for A2, else unused).
/// \param part   optional per-point Part (A2); otherwise a point is lid unless
///               x > hinge.x and y < hinge.y (from its NOCS coordinate if given).
/// The new bbox is analytic: A1 maps the box +-e/2 to +-(gamma e)/2 (gamma_max
/// on the axis; S is monotone), A2 unites the base box and the rotated lid
/// corners. Returns the applied record (center, diag, clamped angle).
DeformationRecord DeformPointCloud(const DeformationRecord& d, Points3f* points, Points3f* nocs,
                                   Vec3d* size, const Articulation* art = nullptr,
                                   const std::vector<uint8_t>* part = nullptr,
                                   const DeformationOptions& options = {});

}  // namespace rbpsim::shapes
