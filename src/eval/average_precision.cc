#include "eval/average_precision.h"

#include <algorithm>

namespace rbpsim::eval {

double VocAveragePrecision(const std::vector<uint8_t>& matched, int64_t num_gt) {
  if (num_gt <= 0) return 0.0;
  const size_t n = matched.size();
  // precision[k] for k = 1..n (index k), padded with 0 at 0 and n + 1.
  std::vector<double> precision(n + 2, 0.0);
  std::vector<double> recall(n + 2, 0.0);
  int64_t tp = 0;
  for (size_t k = 0; k < n; ++k) {
    tp += matched[k] ? 1 : 0;
    precision[k + 1] = static_cast<double>(tp) / static_cast<double>(k + 1);
    recall[k + 1] = static_cast<double>(static_cast<float>(tp) / static_cast<float>(num_gt));
  }
  recall[n + 1] = 1.0;
  for (size_t i = n + 1; i-- > 0;) precision[i] = std::max(precision[i], precision[i + 1]);
  double ap = 0.0;
  for (size_t i = 1; i < n + 2; ++i)
    if (recall[i] != recall[i - 1]) ap += (recall[i] - recall[i - 1]) * precision[i];
  return ap;
}

double VocAveragePrecisionOfBit(const uint8_t* flags, size_t n, int bit, int64_t num_gt,
                                ApScratch& scratch) {
  if (num_gt <= 0) return 0.0;
  // The positions of the true positives, gathered without branches (whether a
  // prediction is one is unpredictable).
  scratch.position.resize(n);
  scratch.term.resize(n);
  double* position = scratch.position.data();
  size_t tp = 0;
  for (size_t k = 0; k < n; ++k) {
    position[tp] = static_cast<double>(k + 1);
    tp += (flags[k] >> bit) & 1;
  }
  if (tp == 0) return 0.0;  // recall steps only at the padded end, times precision 0
  // recall_{t+1} - recall_t in VocAveragePrecision's float32 recalls.
  if (scratch.steps_for != num_gt || scratch.recall_step.size() < tp) {
    const float gts = static_cast<float>(num_gt);
    const size_t count = std::max<size_t>(tp, static_cast<size_t>(num_gt));
    scratch.recall_step.resize(count);
    for (size_t t = 0; t < count; ++t)
      scratch.recall_step[t] = static_cast<double>(static_cast<float>(t + 1) / gts) -
                               static_cast<double>(static_cast<float>(t) / gts);
    scratch.steps_for = num_gt;
  }
  // From the last true positive back: the precision envelope (its maximum over
  // later predictions is reached at a true positive: a false positive has the
  // precision of the true positive before it over a larger count) and each
  // term (recall_t - recall_{t-1}) * envelope.
  double* term = scratch.term.data();
  const double* step = scratch.recall_step.data();
  double envelope = 0.0;
  for (size_t t = tp; t-- > 0;) {
    envelope = std::max(static_cast<double>(t + 1) / position[t], envelope);
    term[t] = step[t] * envelope;
  }
  double ap = 0.0;  // summed in ascending order, as VocAveragePrecision does
  for (size_t t = 0; t < tp; ++t) ap += term[t];
  return ap;
}

}  // namespace rbpsim::eval
