#pragma once
// From suites to breaking-point searches (breaking_point.h): which factor
// values are inside the training suite's range, how far to search, and the
// one-cell suite that evaluates a value.
//
//   axis             parameter x                      inside (baseline)          end
//   noise_level      sensor level                     training level             2 x the test's
//   largest mask_error       segmentation level               training level             2 x the
//   test's largest deform_strength  A1 strength (A2 for laptops)     training strength          2 x
//   the test's largest occlusion        visib_fract window centre        centre of the training 0.1
//                    (window x +- 0.1, occluder       occluders' visib range
//                    in every frame)
//   lid_angle_deg    opening window centre (x +- 15°), 90°                       170° ("opening")
//   and
//                    laptops only                                                10° ("closing")
//   family           train -> heldout (categorical)   the training family        heldout
// The first values searched are the test suite's own values of the axis
// (mapped to x) that lie between inside and end; the tolerance is
// `tolerance_share` of |end - inside|.

#include <string>
#include <vector>

#include "coverage/breaking_point.h"
#include "scene/suite.h"

namespace rbpsim::coverage {

/// The searches for axis `name` of `test` (one, or two for lid_angle_deg).
/// InputError naming the axis when `test` has no such sweep axis or it is unknown.
std::vector<BreakingAxis> BreakingAxesFor(const scene::Suite& train, const scene::Suite& test,
                                          const std::string& name, double tolerance_share = 0.1);

/// The names of `test`'s sweep axes, in order.
std::vector<std::string> SweepAxisNames(const scene::Suite& test);

/// `test` without its sweep, with one cell setting `axis` to `value`, `frames`
/// frames, and batch `batch`'s seed (the same for every value: common random
/// numbers). The suite name names the value and batch, so that records of
/// different batches are different images.
scene::Suite BreakingSuite(const scene::Suite& test, const BreakingAxis& axis, double value,
                           int batch, int frames);

}  // namespace rbpsim::coverage
