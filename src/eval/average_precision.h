#pragma once
// VOC all-point average precision as the NOCS / RBP-Pose evaluation computes it
// (eval_utils_cass.py compute_ap_from_matches_scores).

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rbpsim::eval {

/// AP in [0, 1] of predictions already sorted by descending score.
/// `matched[k]` says whether the k-th prediction is a true positive; `num_gt`
/// is the number of ground-truth objects (the recall denominator).
/// Precision/recall are padded [0, ..., 0] / [0, ..., 1], the precision is made
/// monotone from the right, and AP = sum over recall steps of dRecall * precision.
/// As in the official code, recall is computed in float32. With num_gt == 0 the
/// official code divides by zero; we return 0.
double VocAveragePrecision(const std::vector<uint8_t>& matched, int64_t num_gt);

/// Buffers of VocAveragePrecisionOfBit, kept between calls (no allocation once
/// large enough); the recall steps of the last num_gt are reused.
struct ApScratch {
  std::vector<double> position, term, recall_step;
  int64_t steps_for = -1;  ///< num_gt of recall_step
};

/// The same AP, bit for bit, where prediction k is a true positive when bit
/// `bit` of flags[k] is set. It visits only what changes the sum: the precision
/// envelope at each true positive (recall steps only there; the final step to
/// recall 1 is multiplied by the padded precision 0). What resampling calls.
double VocAveragePrecisionOfBit(const uint8_t* flags, size_t n, int bit, int64_t num_gt,
                                ApScratch& scratch);

}  // namespace rbpsim::eval
