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

}  // namespace rbpsim::eval
