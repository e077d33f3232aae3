#include "report/metrics_json.h"

#include "core/error.h"

namespace rbpsim::report {
namespace {

using json = nlohmann::json;

json StatsToJson(const eval::ErrorStats& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"median", s.median}, {"p90", s.p90}};
}

json PerClass(const eval::Summary& summary, bool with_curves) {
  json j = json::object();
  for (const auto& [category, m] : summary.per_class)
    j[std::string(CategoryName(category))] = MetricsToJson(m, with_curves);
  return j;
}

}  // namespace

json MetricsToJson(const eval::Metrics& m, bool with_curves) {
  json j = {{"counts",
             {{"objects", m.num_objects},
              {"predictions", m.num_predictions},
              {"failures", m.num_failures},
              {"failure_rate", m.failure_rate}}},
            {"percent",
             {{"IoU25", m.iou25},
              {"IoU50", m.iou50},
              {"IoU75", m.iou75},
              {"IoU25_true", m.iou25_true},
              {"IoU50_true", m.iou50_true},
              {"IoU75_true", m.iou75_true},
              {"5deg2cm", m.deg5_cm2},
              {"5deg5cm", m.deg5_cm5},
              {"10deg2cm", m.deg10_cm2},
              {"10deg5cm", m.deg10_cm5},
              {"10deg10cm", m.deg10_cm10}}},
            {"errors",
             {{"rotation_deg", StatsToJson(m.rotation_deg)},
              {"translation_cm", StatsToJson(m.translation_cm)},
              {"size_rel", StatsToJson(m.size_rel)}}}};
  if (with_curves)
    j["curves"] = {{"ap_iou_legacy", m.ap_iou_legacy},
                   {"ap_iou_true", m.ap_iou_true},
                   {"ap_degree", m.ap_degree},
                   {"ap_shift", m.ap_shift}};
  return j;
}

json SummaryToJson(const eval::Summary& summary, bool with_curves) {
  return {{"overall", MetricsToJson(summary.mean, with_curves)},
          {"per_class", PerClass(summary, with_curves)}};
}

json BuildMetricsJson(const std::vector<eval::Record>& records, const RunInfo& run,
                      const eval::SummaryOptions& options, const std::set<std::string>& ignore) {
  const eval::Summary summary = eval::Summarize(records, options);
  std::vector<double> degrees = options.degree_thresholds, shifts = options.shift_thresholds_cm;
  degrees.push_back(360.0);
  shifts.push_back(100.0);
  json doc = {
      {"schema", "rbpsim.metrics"},
      {"schema_version", kMetricsSchemaVersion},
      {"run",
       {{"suite", run.suite},
        {"seed", run.seed},
        {"estimator", run.estimator},
        {"commit", run.commit.empty() ? "unknown" : run.commit},
        {"num_frames", run.num_frames},
        {"timing", run.timing}}},
      {"grids", {{"iou", options.iou_thresholds}, {"degree", degrees}, {"shift_cm", shifts}}},
      {"overall", MetricsToJson(summary.mean)},
      {"per_class", PerClass(summary, true)},
      {"per_cell", json::object()}};
  bool any_factors = false;
  for (const eval::Record& r : records)
    for (const auto& [name, value] : r.factors) any_factors = any_factors || !ignore.count(name);
  if (any_factors) {
    std::map<std::string, std::map<std::string, std::string>> cell_factors;
    for (const eval::Record& r : records) {
      std::map<std::string, std::string> factors;
      for (const auto& [name, value] : r.factors)
        if (!ignore.count(name)) factors[name] = value;
      cell_factors.emplace(eval::CellKey(r, ignore), factors);
    }
    for (const auto& [key, cell] : eval::SummarizeByCell(records, options, ignore)) {
      json entry = SummaryToJson(cell, false);
      entry["factors"] = cell_factors.at(key);
      doc["per_cell"][key] = std::move(entry);
    }
  }
  return doc;
}

void WriteMetricsJson(const fs::path& path, const std::vector<eval::Record>& records,
                      const RunInfo& run, const eval::SummaryOptions& options,
                      const std::set<std::string>& ignore) {
  WriteFileAtomic(path, BuildMetricsJson(records, run, options, ignore).dump(2) + "\n");
}

json ReadMetricsJson(const fs::path& path) {
  json doc;
  try {
    doc = json::parse(ReadFile(path));
  } catch (const json::exception& e) {  // parse_error, or out_of_range: "1e309"
    ThrowInputError("{}: malformed JSON ({})", path.string(), e.what());
  }
  if (!doc.is_object() || doc.value("schema", "") != "rbpsim.metrics")
    ThrowInputError("{}: not an rbpsim metrics file (schema must be \"rbpsim.metrics\")",
                    path.string());
  const json version = doc.value("schema_version", json());
  if (!version.is_number_integer() || version.get<int>() != kMetricsSchemaVersion)
    ThrowInputError("{}: unsupported schema_version {} (this build reads {})", path.string(),
                    version.dump(), kMetricsSchemaVersion);
  return doc;
}

}  // namespace rbpsim::report
