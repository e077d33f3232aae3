#include "eval/summary.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "core/error.h"
#include "eval/average_precision.h"
#include "eval/box_iou.h"
#include "eval/pose_error.h"

namespace rbpsim::eval {
namespace {

constexpr double kLargestDegree = 360.0;  // appended by the official code
constexpr double kLargestShiftCm = 100.0;

struct PosePair {
  double deg, cm;
};

// The reported (deg, cm) pairs, in Metrics field order.
constexpr PosePair kReportedPairs[] = {{5, 2}, {5, 5}, {10, 2}, {10, 5}, {10, 10}};

std::vector<double> Grid(double start, double step, int count) {
  std::vector<double> grid;
  // i / k rather than i * step: the official grids are [i / 100], [i / 2].
  const double k = 1.0 / step;
  for (int i = 0; i < count; ++i) grid.push_back(start + i / k);
  return grid;
}

int IndexOf(const std::vector<double>& grid, double value) {
  for (size_t i = 0; i < grid.size(); ++i)
    if (std::abs(grid[i] - value) < 1e-9) return static_cast<int>(i);
  return -1;
}

// Matches and scores of one class over all images.
struct ClassAccumulator {
  int64_t num_gt = 0;
  std::vector<double> scores;                       // every prediction
  std::vector<std::vector<uint8_t>> legacy, truth;  // [threshold][prediction]
  int64_t pose_num_gt = 0;                          // gts matched at IoU 0.1
  std::vector<double> pose_scores;                  // preds matched at IoU 0.1
  std::vector<std::vector<uint8_t>> pose;           // [pose pair][prediction]
};

// Official compute_3d_matches for one image and one class. `overlaps` [P][G]
// (float32, as the official array), predictions already in descending score.
// gt_order[i] lists the gts by descending overlap with prediction i.
void MatchIou(const std::vector<std::vector<float>>& overlaps,
              const std::vector<std::vector<int>>& gt_order, double threshold,
              std::vector<int>& pred_match, std::vector<int>& gt_match) {
  std::fill(pred_match.begin(), pred_match.end(), -1);
  std::fill(gt_match.begin(), gt_match.end(), -1);
  for (size_t i = 0; i < overlaps.size(); ++i) {
    for (int j : gt_order[i]) {
      if (gt_match[j] > -1) continue;
      const double iou = overlaps[i][j];
      if (iou < threshold) break;
      if (iou > threshold) {  // a tie with the threshold neither matches nor stops
        gt_match[j] = static_cast<int>(i);
        pred_match[i] = j;
        break;
      }
    }
  }
}

// Official compute_match_from_degree_cm for one (deg, cm) pair. errors[i][j] =
// (deg, cm); order[i] lists the gts by ascending deg + cm.
void MatchPose(const std::vector<std::vector<std::pair<double, double>>>& errors,
               const std::vector<std::vector<int>>& order, PosePair pair, int num_gt,
               std::vector<uint8_t>& pred_matched) {
  std::vector<uint8_t> gt_taken(num_gt, 0);
  for (size_t i = 0; i < errors.size(); ++i) {
    pred_matched[i] = 0;
    for (int j : order[i]) {
      if (gt_taken[j]) continue;
      if (errors[i][j].first > pair.deg || errors[i][j].second > pair.cm) continue;
      gt_taken[j] = 1;
      pred_matched[i] = 1;
      break;
    }
  }
}

// Sorts `indices` of `keys` stably in ascending (or descending) key order.
template <typename Key>
std::vector<int> StableOrder(int n, Key key, bool descending) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return descending ? key(a) > key(b) : key(a) < key(b); });
  return order;
}

class Summarizer {
 public:
  Summarizer(const std::vector<Record>& records, const SummaryOptions& options)
      : records_(records), options_(options) {
    degrees_ = options.degree_thresholds;
    degrees_.push_back(kLargestDegree);
    shifts_ = options.shift_thresholds_cm;
    shifts_.push_back(kLargestShiftCm);
    for (double d : degrees_) pairs_.push_back({d, kLargestShiftCm});
    for (double c : shifts_) pairs_.push_back({kLargestDegree, c});
    for (const PosePair& p : kReportedPairs) pairs_.push_back(p);
    pose_index_ = IndexOf(options.iou_thresholds, options.iou_pose_threshold);
  }

  Summary Run() {
    Summary summary;
    summary.options = options_;
    const std::vector<Group> groups = Groups();
    for (size_t begin = 0; begin < groups.size();) {
      const Category category = groups[begin].category;
      ClassAccumulator acc = NewAccumulator();
      std::vector<int> members;
      size_t end = begin;
      for (; end < groups.size() && groups[end].category == category; ++end) {
        AddImage(groups[end].records, acc);
        members.insert(members.end(), groups[end].records.begin(), groups[end].records.end());
      }
      summary.per_class[category] = Finish(acc, members);
      begin = end;
    }
    summary.mean = Mean(summary.per_class);
    return summary;
  }

  // Each image's matching outcome at the reported thresholds (see MatchImages).
  std::vector<ImageMatches> Images() {
    const std::vector<Group> groups = Groups();
    std::map<std::pair<int, int>, ImageMatches> images;  // (suite id, frame)
    const auto& iou = options_.iou_thresholds;
    const int legacy_index[3] = {IndexOf(iou, 0.25), IndexOf(iou, 0.5), IndexOf(iou, 0.75)};
    const size_t pose_first = degrees_.size() + shifts_.size();  // the reported pairs
    for (const Group& g : groups) {
      ClassAccumulator acc = NewAccumulator();
      AddImage(g.records, acc);
      ImageClassMatches m;
      m.category = g.category;
      m.num_gt = acc.num_gt;
      m.scores = acc.scores;
      for (size_t i = 0; i < acc.scores.size(); ++i) {
        uint8_t tp = 0;
        for (int k = 0; k < 3; ++k)
          tp |= static_cast<uint8_t>((acc.legacy[legacy_index[k]][i] << k) |
                                     (acc.truth[legacy_index[k]][i] << (3 + k)));
        m.iou_tp.push_back(tp);
      }
      m.pose_num_gt = acc.pose_num_gt;
      m.pose_scores = acc.pose_scores;
      for (size_t i = 0; i < acc.pose_scores.size(); ++i) {
        uint8_t tp = 0;
        for (size_t k = 0; k < 5; ++k) tp |= static_cast<uint8_t>(acc.pose[pose_first + k][i] << k);
        m.pose_tp.push_back(tp);
      }
      ImageMatches& image = images[{g.suite_id, g.frame}];
      image.suite = records_[g.records.front()].suite;
      image.frame = g.frame;
      image.classes.push_back(std::move(m));
    }
    std::vector<ImageMatches> out;
    for (auto& [key, image] : images) {
      std::stable_sort(image.classes.begin(), image.classes.end(),
                       [](const ImageClassMatches& a, const ImageClassMatches& b) {
                         return a.category < b.category;
                       });
      out.push_back(std::move(image));
    }
    return out;
  }

 private:
  // Records of one class in one image (suite, frame), in record order.
  struct Group {
    Category category;
    int suite_id, frame;
    std::vector<int> records;
  };

  // Matching groups ordered by class, then suite (first appearance), then frame.
  std::vector<Group> Groups() const {
    std::unordered_map<std::string, int> suite_ids;
    std::vector<int> suite_of(records_.size());
    for (size_t k = 0; k < records_.size(); ++k)
      suite_of[k] =
          suite_ids.emplace(records_[k].suite, static_cast<int>(suite_ids.size())).first->second;
    std::vector<int> order(records_.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      const Record &ra = records_[a], &rb = records_[b];
      if (ra.category != rb.category) return ra.category < rb.category;
      if (suite_of[a] != suite_of[b]) return suite_of[a] < suite_of[b];
      return ra.frame < rb.frame;
    });
    std::vector<Group> groups;
    for (int k : order) {
      const Record& r = records_[k];
      if (groups.empty() || groups.back().category != r.category ||
          groups.back().suite_id != suite_of[k] || groups.back().frame != r.frame)
        groups.push_back({r.category, suite_of[k], r.frame, {}});
      groups.back().records.push_back(k);
    }
    return groups;
  }

  ClassAccumulator NewAccumulator() const {
    ClassAccumulator acc;
    acc.legacy.resize(options_.iou_thresholds.size());
    acc.truth.resize(options_.iou_thresholds.size());
    acc.pose.resize(pairs_.size());
    return acc;
  }

  // Adds one image's records of one class (`gts`, in record order).
  void AddImage(const std::vector<int>& gts, ClassAccumulator& acc) const {
    const int num_gt = static_cast<int>(gts.size());
    acc.num_gt += num_gt;
    std::vector<int> preds;
    for (int k : gts)
      if (records_[k].has_prediction) preds.push_back(k);
    preds = Reorder(preds, StableOrder(
                               static_cast<int>(preds.size()),
                               [&](int i) { return records_[preds[i]].score; }, true));
    const int num_pred = static_cast<int>(preds.size());
    if (num_pred == 0) return;  // nothing to match; the gts count in num_gt only
    if (num_gt == 1) return AddSingle(records_[preds[0]], acc);

    // IoU overlaps [pred][gt], float32 like the official array.
    std::vector<std::vector<float>> legacy(num_pred, std::vector<float>(num_gt));
    std::vector<std::vector<float>> truth(num_pred, std::vector<float>(num_gt));
    for (int i = 0; i < num_pred; ++i) {
      const Record& p = records_[preds[i]];
      for (int j = 0; j < num_gt; ++j) {
        const Record& g = records_[gts[j]];
        if (preds[i] == gts[j]) {
          legacy[i][j] = static_cast<float>(p.errors.iou_legacy);
          truth[i][j] = static_cast<float>(p.errors.iou_true);
        } else {
          legacy[i][j] = static_cast<float>(LegacyNocsIou(p.pred, g.gt, g.y_symmetric()));
          truth[i][j] = static_cast<float>(TrueIou(p.pred, g.gt, g.y_symmetric()));
        }
      }
    }
    const auto legacy_order = GtOrder(legacy, num_gt);
    const auto truth_order = GtOrder(truth, num_gt);

    for (int i = 0; i < num_pred; ++i) acc.scores.push_back(records_[preds[i]].score);
    std::vector<int> pred_match(num_pred), gt_match(num_gt);
    std::vector<int> pose_preds, pose_gts;
    for (size_t s = 0; s < options_.iou_thresholds.size(); ++s) {
      const double threshold = options_.iou_thresholds[s];
      MatchIou(truth, truth_order, threshold, pred_match, gt_match);
      for (int i = 0; i < num_pred; ++i) acc.truth[s].push_back(pred_match[i] > -1);
      MatchIou(legacy, legacy_order, threshold, pred_match, gt_match);
      for (int i = 0; i < num_pred; ++i) acc.legacy[s].push_back(pred_match[i] > -1);
      if (static_cast<int>(s) == pose_index_) {
        for (int i = 0; i < num_pred; ++i)
          if (pred_match[i] > -1) pose_preds.push_back(preds[i]);
        for (int j = 0; j < num_gt; ++j)
          if (gt_match[j] > -1) pose_gts.push_back(gts[j]);
      }
    }
    AddPose(pose_preds, pose_gts, acc);
  }

  // The common image with one object of the class and its own prediction: the
  // greedy matching reduces to "iou > threshold" and "deg <= d and cm <= c".
  void AddSingle(const Record& r, ClassAccumulator& acc) const {
    const float legacy = static_cast<float>(r.errors.iou_legacy);
    const float truth = static_cast<float>(r.errors.iou_true);
    acc.scores.push_back(r.score);
    for (size_t s = 0; s < options_.iou_thresholds.size(); ++s) {
      acc.legacy[s].push_back(legacy > options_.iou_thresholds[s]);
      acc.truth[s].push_back(truth > options_.iou_thresholds[s]);
    }
    if (!(legacy > options_.iou_pose_threshold)) return;
    acc.pose_num_gt += 1;
    acc.pose_scores.push_back(r.score);
    for (size_t q = 0; q < pairs_.size(); ++q)
      acc.pose[q].push_back(r.errors.rotation_deg <= pairs_[q].deg &&
                            r.errors.translation_cm <= pairs_[q].cm);
  }

  // Pose matching on the pairs matched at IoU 0.1 (use_matches_for_pose=True).
  void AddPose(const std::vector<int>& preds, const std::vector<int>& gts,
               ClassAccumulator& acc) const {
    const int num_pred = static_cast<int>(preds.size()), num_gt = static_cast<int>(gts.size());
    acc.pose_num_gt += num_gt;
    std::vector<std::vector<std::pair<double, double>>> errors(
        num_pred, std::vector<std::pair<double, double>>(num_gt));
    std::vector<std::vector<int>> order(num_pred);
    for (int i = 0; i < num_pred; ++i) {
      const Record& p = records_[preds[i]];
      for (int j = 0; j < num_gt; ++j) {
        const Record& g = records_[gts[j]];
        if (preds[i] == gts[j]) {
          errors[i][j] = {p.errors.rotation_deg, p.errors.translation_cm};
        } else {
          errors[i][j] = {
              RotationErrorDeg(p.pred.camera_from_object.R, g.gt.camera_from_object.R,
                               g.y_symmetric()),
              TranslationErrorCm(p.pred.camera_from_object.t, g.gt.camera_from_object.t)};
        }
      }
      order[i] = StableOrder(
          num_gt, [&](int j) { return errors[i][j].first + errors[i][j].second; }, false);
      acc.pose_scores.push_back(p.score);
    }
    std::vector<uint8_t> matched(num_pred);
    for (size_t q = 0; q < pairs_.size(); ++q) {
      MatchPose(errors, order, pairs_[q], num_gt, matched);
      acc.pose[q].insert(acc.pose[q].end(), matched.begin(), matched.end());
    }
  }

  static std::vector<std::vector<int>> GtOrder(const std::vector<std::vector<float>>& overlaps,
                                               int num_gt) {
    std::vector<std::vector<int>> order;
    for (const auto& row : overlaps)
      order.push_back(StableOrder(
          num_gt, [&](int j) { return row[j]; }, true));
    return order;
  }

  static std::vector<int> Reorder(const std::vector<int>& v, const std::vector<int>& order) {
    std::vector<int> out;
    out.reserve(v.size());
    for (int i : order) out.push_back(v[i]);
    return out;
  }

  // APs of one family: predictions sorted by descending score over all images.
  static std::vector<double> Aps(const std::vector<double>& scores,
                                 const std::vector<std::vector<uint8_t>>& matched, int64_t num_gt) {
    const std::vector<int> order = StableOrder(
        static_cast<int>(scores.size()), [&](int i) { return scores[i]; }, true);
    std::vector<double> aps;
    std::vector<uint8_t> sorted(scores.size());
    for (const auto& flags : matched) {
      for (size_t k = 0; k < order.size(); ++k) sorted[k] = flags[order[k]];
      aps.push_back(VocAveragePrecision(sorted, num_gt));
    }
    return aps;
  }

  Metrics Finish(const ClassAccumulator& acc, const std::vector<int>& members) const {
    Metrics m;
    m.ap_iou_legacy = Aps(acc.scores, acc.legacy, acc.num_gt);
    m.ap_iou_true = Aps(acc.scores, acc.truth, acc.num_gt);
    const std::vector<double> pose = Aps(acc.pose_scores, acc.pose, acc.pose_num_gt);
    m.ap_degree.assign(pose.begin(), pose.begin() + degrees_.size());
    m.ap_shift.assign(pose.begin() + degrees_.size(),
                      pose.begin() + degrees_.size() + shifts_.size());
    const double* reported = pose.data() + degrees_.size() + shifts_.size();
    m.deg5_cm2 = 100 * reported[0];
    m.deg5_cm5 = 100 * reported[1];
    m.deg10_cm2 = 100 * reported[2];
    m.deg10_cm5 = 100 * reported[3];
    m.deg10_cm10 = 100 * reported[4];
    const auto& iou = options_.iou_thresholds;
    m.iou25 = 100 * m.ap_iou_legacy[IndexOf(iou, 0.25)];
    m.iou50 = 100 * m.ap_iou_legacy[IndexOf(iou, 0.5)];
    m.iou75 = 100 * m.ap_iou_legacy[IndexOf(iou, 0.75)];
    m.iou25_true = 100 * m.ap_iou_true[IndexOf(iou, 0.25)];
    m.iou50_true = 100 * m.ap_iou_true[IndexOf(iou, 0.5)];
    m.iou75_true = 100 * m.ap_iou_true[IndexOf(iou, 0.75)];
    AddCountsAndStats(members, m);
    return m;
  }

  void AddCountsAndStats(const std::vector<int>& members, Metrics& m) const {
    std::vector<double> rot, trans, size;
    for (int k : members) {
      const Record& r = records_[k];
      if (!r.has_prediction) continue;
      rot.push_back(r.errors.rotation_deg);
      trans.push_back(r.errors.translation_cm);
      size.push_back(r.errors.SizeRelMean());
    }
    m.num_objects = static_cast<int64_t>(members.size());
    m.num_predictions = static_cast<int64_t>(rot.size());
    m.num_failures = m.num_objects - m.num_predictions;
    m.failure_rate = m.num_objects ? static_cast<double>(m.num_failures) / m.num_objects : 0.0;
    m.rotation_deg = ComputeStats(std::move(rot));
    m.translation_cm = ComputeStats(std::move(trans));
    m.size_rel = ComputeStats(std::move(size));
  }

  // Mean over the classes present; counts summed, statistics pooled.
  Metrics Mean(const std::map<Category, Metrics>& per_class) const {
    Metrics mean;
    mean.ap_iou_legacy.assign(options_.iou_thresholds.size(), 0.0);
    mean.ap_iou_true.assign(options_.iou_thresholds.size(), 0.0);
    mean.ap_degree.assign(degrees_.size(), 0.0);
    mean.ap_shift.assign(shifts_.size(), 0.0);
    std::vector<int> all(records_.size());
    std::iota(all.begin(), all.end(), 0);
    AddCountsAndStats(all, mean);
    if (per_class.empty()) return mean;
    const double w = 1.0 / per_class.size();
    auto add = [w](std::vector<double>& to, const std::vector<double>& from) {
      for (size_t i = 0; i < to.size(); ++i) to[i] += w * from[i];
    };
    for (const auto& [category, m] : per_class) {
      add(mean.ap_iou_legacy, m.ap_iou_legacy);
      add(mean.ap_iou_true, m.ap_iou_true);
      add(mean.ap_degree, m.ap_degree);
      add(mean.ap_shift, m.ap_shift);
      for (auto field :
           {&Metrics::iou25, &Metrics::iou50, &Metrics::iou75, &Metrics::iou25_true,
            &Metrics::iou50_true, &Metrics::iou75_true, &Metrics::deg5_cm2, &Metrics::deg5_cm5,
            &Metrics::deg10_cm2, &Metrics::deg10_cm5, &Metrics::deg10_cm10})
        mean.*field += w * m.*field;
    }
    return mean;
  }

  const std::vector<Record>& records_;
  const SummaryOptions& options_;
  std::vector<double> degrees_, shifts_;  // with 360 / 100 appended
  std::vector<PosePair> pairs_;           // degree curve, shift curve, reported pairs
  int pose_index_ = -1;
};

void CheckGrid(const std::vector<double>& grid, const char* name) {
  if (grid.empty()) ThrowInputError("summary options: {} is empty", name);
  for (size_t i = 1; i < grid.size(); ++i)
    if (!(grid[i] > grid[i - 1]))
      ThrowInputError("summary options: {} must be strictly increasing", name);
}

}  // namespace

SummaryOptions::SummaryOptions()
    : iou_thresholds(Grid(0.0, 0.01, 101)),
      degree_thresholds(Grid(0.0, 1.0, 61)),
      shift_thresholds_cm(Grid(0.0, 0.5, 21)) {}

void SummaryOptions::Check() const {
  CheckGrid(iou_thresholds, "iou_thresholds");
  CheckGrid(degree_thresholds, "degree_thresholds");
  CheckGrid(shift_thresholds_cm, "shift_thresholds_cm");
  for (double needed : {0.25, 0.5, 0.75, iou_pose_threshold})
    if (IndexOf(iou_thresholds, needed) < 0)
      ThrowInputError("summary options: iou_thresholds must contain {}", needed);
}

ErrorStats ComputeStats(std::vector<double> values) {
  ErrorStats s;
  s.count = static_cast<int64_t>(values.size());
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
  // numpy.percentile, method "linear": position q * (n - 1).
  auto percentile = [&](double q) {
    const double pos = q * (values.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(pos));
    const size_t hi = std::min(lo + 1, values.size() - 1);
    return values[lo] + (pos - lo) * (values[hi] - values[lo]);
  };
  s.median = percentile(0.5);
  s.p90 = percentile(0.9);
  return s;
}

Summary Summarize(const std::vector<Record>& records, const SummaryOptions& options) {
  options.Check();
  return Summarizer(records, options).Run();
}

std::map<std::string, Summary> SummarizeByFactor(const std::vector<Record>& records,
                                                 const std::string& name,
                                                 const SummaryOptions& options) {
  std::map<std::string, std::vector<Record>> groups;
  for (const Record& r : records) {
    const auto it = r.factors.find(name);
    groups[it == r.factors.end() ? std::string() : it->second].push_back(r);
  }
  std::map<std::string, Summary> out;
  for (const auto& [value, group] : groups) out[value] = Summarize(group, options);
  return out;
}

std::string CellKey(const Record& record, const std::set<std::string>& ignore) {
  std::string key;
  for (const auto& [name, value] : record.factors) {
    if (ignore.count(name)) continue;
    if (!key.empty()) key += ',';
    key += name + "=" + value;
  }
  return key;
}

std::map<std::string, Summary> SummarizeByCell(const std::vector<Record>& records,
                                               const SummaryOptions& options,
                                               const std::set<std::string>& ignore) {
  std::map<std::string, std::vector<Record>> groups;
  for (const Record& r : records) groups[CellKey(r, ignore)].push_back(r);
  std::map<std::string, Summary> out;
  for (const auto& [key, group] : groups) out[key] = Summarize(group, options);
  return out;
}

}  // namespace rbpsim::eval

namespace rbpsim::eval {

const std::array<const char*, kNumReported> kReportedNames = {
    "IoU25",   "IoU50",   "IoU75",    "IoU25_true", "IoU50_true", "IoU75_true",
    "5deg2cm", "5deg5cm", "10deg2cm", "10deg5cm",   "10deg10cm"};

std::array<double, kNumReported> ReportedValues(const Metrics& m) {
  return {m.iou25,    m.iou50,    m.iou75,     m.iou25_true, m.iou50_true, m.iou75_true,
          m.deg5_cm2, m.deg5_cm5, m.deg10_cm2, m.deg10_cm5,  m.deg10_cm10};
}

std::vector<ImageMatches> MatchImages(const std::vector<Record>& records,
                                      const SummaryOptions& options) {
  options.Check();
  return Summarizer(records, options).Images();
}

std::array<double, kNumReported> ReportedApCalculator::operator()(
    const std::vector<int>& selection) {
  // Per class: the selected images' predictions concatenated in selection order,
  // then, as Summarize's Finish, a stable sort by descending score and VOC AP.
  std::array<bool, kNumCategories> present{};
  for (Pool& p : pools_) {
    p.num_gt = p.pose_num_gt = 0;
    p.iou.clear();
    p.pose.clear();
  }
  for (int index : selection) {
    RBPSIM_CHECK_LT(static_cast<size_t>(index), images_.size());
    for (const ImageClassMatches& m : images_[index].classes) {
      Pool& p = pools_[CategoryId(m.category)];
      present[CategoryId(m.category)] = true;
      p.num_gt += m.num_gt;
      p.pose_num_gt += m.pose_num_gt;
      for (size_t i = 0; i < m.scores.size(); ++i)
        p.iou.push_back({m.scores[i], static_cast<int>(p.iou.size()), m.iou_tp[i]});
      for (size_t i = 0; i < m.pose_scores.size(); ++i)
        p.pose.push_back({m.pose_scores[i], static_cast<int>(p.pose.size()), m.pose_tp[i]});
    }
  }
  int num_present = 0;
  for (bool b : present) num_present += b;
  std::array<double, kNumReported> mean{};
  if (num_present == 0) return mean;
  const double w = 1.0 / num_present;
  for (Category c : kAllCategories) {
    if (!present[CategoryId(c)]) continue;
    Pool& p = pools_[CategoryId(c)];
    FamilyAps(p.iou, p.num_gt, 6, w, mean.data());
    FamilyAps(p.pose, p.pose_num_gt, 5, w, mean.data() + 6);
  }
  return mean;
}

void ReportedApCalculator::FamilyAps(std::vector<Prediction>& predictions, int64_t num_gt,
                                     int num_metrics, double weight, double* out) {
  // Descending score, ties in concatenation order: the order of a stable sort,
  // without its buffer.
  std::sort(predictions.begin(), predictions.end(), [](const Prediction& a, const Prediction& b) {
    return a.score != b.score ? a.score > b.score : a.position < b.position;
  });
  flags_.resize(predictions.size());
  for (size_t i = 0; i < predictions.size(); ++i) flags_[i] = predictions[i].flags;
  for (int k = 0; k < num_metrics; ++k)
    out[k] += weight *
              (100 * VocAveragePrecisionOfBit(flags_.data(), flags_.size(), k, num_gt, scratch_));
}

std::array<double, kNumReported> ReportedAps(const std::vector<ImageMatches>& images,
                                             const std::vector<int>& selection) {
  return ReportedApCalculator(images)(selection);
}

}  // namespace rbpsim::eval
