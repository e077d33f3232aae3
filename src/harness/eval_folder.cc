#include "harness/eval_folder.h"

#include "harness/build_info.h"
#include "harness/frame_loop.h"
#include "report/html_report.h"
#include "report/metrics_json.h"
#include "report/records_io.h"

namespace rbpsim::harness {

void CheckEvalOutput(const fs::path& out) { CheckReplaceableOutput(out, "metrics.json"); }

eval::Summary WriteEvalFolder(const fs::path& out, EvalRun run,
                              const std::map<std::string, std::string>& extra_files) {
  const auto t_report = internal::Clock::now();
  // A merge keeps the commit of the build that evaluated the shards.
  if (run.info.commit.empty()) run.info.commit = BuildCommit();
  StagingDir staging(out);
  report::WriteRecordsJsonl(staging.staging() / "records.jsonl", run.records);
  report::WriteRecordsCsv(staging.staging() / "records.csv", run.records);
  eval::Summary summary = eval::Summarize(run.records);
  run.info.timing["summary_s"] = internal::Seconds(t_report);
  report::WriteMetricsJson(staging.staging() / "metrics.json", run.records, run.info);
  WriteExampleFrames(staging.staging(), run.examples, run.records);
  // The page reads the files just written, so it shows exactly what they hold.
  report::WriteHtmlReport(staging.staging(), staging.staging() / "index.html");
  for (const auto& [name, bytes] : extra_files) WriteFileAtomic(staging.staging() / name, bytes);
  staging.Commit();
  return summary;
}

}  // namespace rbpsim::harness
