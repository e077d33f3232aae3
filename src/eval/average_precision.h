#pragma once
// VOC all-point average precision as the NOCS / RBP-Pose evaluation computes it
// (eval_utils_cass.py compute_ap_from_matches_scores).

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

}  // namespace rbpsim::eval
