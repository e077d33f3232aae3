#include "harness/eval_shard.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <limits>
#include <map>
#include <sstream>
#include <string>

#include "core/error.h"
#include "core/json_int.h"
#include "harness/build_info.h"
#include "harness/eval_folder.h"
#include "report/metrics_json.h"
#include "report/records_io.h"

namespace rbpsim::harness {
namespace {

using json = nlohmann::json;

// FNV-1a, 64 bit: enough to tell two model files or suite versions apart (no
// adversary here), and fast on a few hundred MB.
uint64_t Fnv1a(std::string_view bytes, uint64_t h = 14695981039346656037ull) {
  for (const unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string Hex(uint64_t h) { return fmt::format("{:016x}", h); }

// A file's content, or a folder's (sorted relative names and contents), so that
// shards on nodes whose paths differ compare by what they read.
std::string DigestPath(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return Hex(Fnv1a(ReadFile(path)));
  if (!fs::is_directory(path, ec)) return "missing";
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(path, ec))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  uint64_t h = Fnv1a("");
  for (const fs::path& f : files) {
    h = Fnv1a(f.lexically_relative(path).generic_string(), h);
    h = Fnv1a(ReadFile(f), h);
  }
  return Hex(h);
}

// Every word of an exec: command that names a file (a script, a model it
// loads), by content, so that editing the script splits the run.
json CommandFiles(const std::string& command) {
  json files = json::object();
  std::istringstream words(command);
  std::string word;
  std::error_code ec;
  while (words >> word)
    if (fs::is_regular_file(word, ec)) files[word] = DigestPath(word);
  return files;
}

// "kind:ARGUMENT" specs name a file (rbp:PATH, torchscript:PATH) or carry an
// argument (exec:COMMAND); a file is identified by its content, anything else
// by its text.
json EstimatorIdentity(const EstimatorOptions& o) {
  json j;
  const size_t colon = o.name.find(':');
  j["kind"] = o.name.substr(0, colon);
  const std::string kind = j["kind"];
  if (colon != std::string::npos) {
    const std::string arg = o.name.substr(colon + 1);
    std::error_code ec;
    if (kind != "exec" && fs::is_regular_file(arg, ec)) {
      j["file_digest"] = DigestPath(arg);
    } else {
      j["argument"] = arg;
    }
  }
  // Only the options the estimator reads, so that a default elsewhere changing
  // does not split one run.
  if (kind == "oracle") {
    j["oracle"] = {{"rotation_noise_deg", o.oracle.rotation_noise_deg},
                   {"translation_noise_m", o.oracle.translation_noise_m},
                   {"size_noise_rel", o.oracle.size_noise_rel},
                   {"failure_rate", o.oracle.failure_rate},
                   {"score", o.oracle.score},
                   {"seed", o.oracle.seed}};
  } else if (kind == "icp") {
    j["priors_digest"] = DigestPath(o.priors);
    j["icp"] = {
        {"min_points", o.icp.min_points},       {"max_points", o.icp.max_points},
        {"coarse_points", o.icp.coarse_points}, {"coarse_iterations", o.icp.coarse_iterations},
        {"refine_top", o.icp.refine_top},       {"max_iterations", o.icp.max_iterations},
        {"tolerance", o.icp.tolerance},         {"min_scale", o.icp.min_scale},
        {"max_scale", o.icp.max_scale},         {"inlier_fraction", o.icp.inlier_fraction},
        {"truncation_m", o.icp.truncation_m},   {"visibility_weight", o.icp.visibility_weight}};
  } else if (kind == "torchscript") {
    j["priors_digest"] = DigestPath(o.priors);  // the model's third input
  } else if (kind == "exec") {
    // The timeout decides which objects a slow child answers at all.
    j["exec_timeout_s"] = o.exec_timeout_s;
    j["command_files"] = CommandFiles(o.name.substr(colon + 1));
  } else {
    j["rbp_preset"] = o.rbp_preset;
  }
  return j;
}

json CommonIdentity(const EstimatorOptions& estimator, const LoopOptions& loop) {
  return {{"estimator", EstimatorIdentity(estimator)},
          {"gt_masks", loop.gt_masks},
          {"rbpsim_commit", BuildCommit()}};
}

// One shard folder as read back for a merge.
struct ShardFolder {
  fs::path dir;
  json manifest;
  Shard shard;
  std::vector<eval::Record> records;
  report::RunInfo info;
};

// A whole number that fits an int (get<int> would wrap 2^32 to 0).
int IntField(const json& doc, const char* key, const fs::path& file) {
  if (!doc.contains(key)) ThrowInputError("{}: \"{}\" missing", file.string(), key);
  return JsonInt(doc.at(key), fmt::format("{}: \"{}\"", file.string(), key));
}

// How many of the frames [0, total) shard `s` owns, without listing them
// (Shard::Frames of a hostile frames_total would allocate gigabytes).
int64_t OwnedFrames(const Shard& s, int total) {
  return s.index < total ? (int64_t{total} - 1 - s.index) / s.count + 1 : 0;
}

// metrics.json's "run" fields a merge carries over; of the right type or absent.
report::RunInfo MergedRunInfo(const json& metrics, const fs::path& file) {
  report::RunInfo info;
  if (!metrics.contains("run") || !metrics["run"].is_object())
    ThrowInputError("{}: \"run\" missing or not an object", file.string());
  const json& run = metrics["run"];
  for (auto [key, out] : {std::pair{"suite", &info.suite}, std::pair{"estimator", &info.estimator},
                          std::pair{"commit", &info.commit}}) {
    if (!run.contains(key)) continue;
    if (!run[key].is_string()) ThrowInputError("{}: run.{} must be a string", file.string(), key);
    *out = run[key].get<std::string>();
  }
  if (run.contains("seed")) {
    if (!run["seed"].is_number_unsigned())  // nlohmann reads every n >= 0 as unsigned
      ThrowInputError("{}: run.seed must be a whole number >= 0", file.string());
    info.seed = run["seed"].get<uint64_t>();
  }
  if (run.contains("timing") && run["timing"].is_object())
    for (const auto& [k, v] : run["timing"].items())
      if (v.is_number()) info.timing[k] = v.get<double>();
  return info;
}

ShardFolder ReadShardFolder(const fs::path& dir) {
  ShardFolder f;
  f.dir = dir;
  const fs::path file = dir / "shard.json";
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    ThrowInputError(
        "{}: not an eval shard (no shard.json; shards are written by eval with a shard)",
        dir.string());
  try {
    f.manifest = json::parse(ReadFile(file));
  } catch (const json::exception& e) {  // parse_error, or out_of_range: "1e309"
    ThrowInputError("{}: malformed JSON ({})", file.string(), e.what());
  }
  if (!f.manifest.is_object() || f.manifest.value("schema", "") != "rbpsim.eval_shard")
    ThrowInputError("{}: not an eval shard manifest (schema must be \"rbpsim.eval_shard\")",
                    file.string());
  if (IntField(f.manifest, "schema_version", file) != kShardSchemaVersion)
    ThrowInputError("{}: unsupported schema_version (this build reads {})", file.string(),
                    kShardSchemaVersion);
  f.shard = {IntField(f.manifest, "shard_index", file), IntField(f.manifest, "shard_count", file)};
  if (f.shard.count < 1 || f.shard.index < 0 || f.shard.index >= f.shard.count)
    ThrowInputError("{}: bad shard {}/{}", file.string(), f.shard.index + 1, f.shard.count);
  if (!f.manifest.contains("run") || !f.manifest["run"].is_object())
    ThrowInputError("{}: \"run\" missing", file.string());

  f.records = report::ReadRecordsJsonl(dir / "records.jsonl");
  const int total = IntField(f.manifest, "frames_total", file);
  if (total < 0) ThrowInputError("{}: frames_total {} is negative", file.string(), total);
  if (static_cast<int>(f.records.size()) != IntField(f.manifest, "records", file))
    ThrowInputError("{}: holds {} records, shard.json says {}", (dir / "records.jsonl").string(),
                    f.records.size(), f.manifest["records"].get<int>());
  if (IntField(f.manifest, "frames", file) != OwnedFrames(f.shard, total))
    ThrowInputError("{}: {} frames, but shard {} of {} frames has {}", file.string(),
                    f.manifest["frames"].get<int>(), f.shard.ToString(), total,
                    OwnedFrames(f.shard, total));
  int last = -1;
  for (const eval::Record& r : f.records) {
    if (r.frame < last || r.frame < 0 || r.frame >= total || !f.shard.Owns(r.frame))
      ThrowInputError("{}: record of frame {} out of order or not of shard {} of {} frames",
                      (dir / "records.jsonl").string(), r.frame, f.shard.ToString(), total);
    last = r.frame;
  }
  f.info = MergedRunInfo(report::ReadMetricsJson(dir / "metrics.json"), dir / "metrics.json");
  return f;
}

// Names the first field of `b`'s identity that differs from `a`'s.
void CheckSameRun(const ShardFolder& a, const ShardFolder& b) {
  const json& ia = a.manifest["run"];
  const json& ib = b.manifest["run"];
  for (const auto& [key, value] : ia.items()) {
    const json other = ib.value(key, json());
    if (other != value)
      ThrowInputError("{}: another run than {}: {} is {}, not {}", b.dir.string(), a.dir.string(),
                      key, other.dump(), value.dump());
  }
  for (const auto& [key, value] : ib.items())
    if (!ia.contains(key))
      ThrowInputError("{}: another run than {}: {} is {}, absent there", b.dir.string(),
                      a.dir.string(), key, value.dump());
  const int fa = a.manifest["frames_total"], fb = b.manifest["frames_total"];
  if (fa != fb)
    ThrowInputError("{}: another frame set than {}: {} frames, not {}", b.dir.string(),
                    a.dir.string(), fb, fa);
  if (a.shard.count != b.shard.count)
    ThrowInputError("{}: shard {} of another split than {} (shard {})", b.dir.string(),
                    b.shard.ToString(), a.dir.string(), a.shard.ToString());
}

bool SamePath(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  const fs::path ca = fs::weakly_canonical(a, ec), cb = fs::weakly_canonical(b, ec);
  return ca == cb;
}

}  // namespace

json SuiteRunIdentity(const fs::path& suite_yaml, const scene::Suite& suite,
                      const EstimatorOptions& estimator, const LoopOptions& loop) {
  json j = CommonIdentity(estimator, loop);
  j["source"] = "suite";
  j["suite"] = suite.name;
  j["seed"] = suite.seed;
  j["suite_digest"] = DigestPath(suite_yaml);
  return j;
}

json DatasetRunIdentity(const DatasetLayout& layout, const EstimatorOptions& estimator,
                        const LoopOptions& loop) {
  json j = CommonIdentity(estimator, loop);
  j["source"] = "data";
  j["data"] = fs::path(layout.name).lexically_normal().filename().string();
  j["layout"] = layout.layout;
  j["split"] = layout.split;
  return j;
}

eval::Summary WriteEvalShard(const fs::path& out, EvalRun run, const json& identity) {
  const json manifest = {{"schema", "rbpsim.eval_shard"},
                         {"schema_version", kShardSchemaVersion},
                         {"shard", run.shard.ToString()},
                         {"shard_index", run.shard.index},
                         {"shard_count", run.shard.count},
                         {"frames_total", run.frames_total},
                         {"frames", run.info.num_frames},
                         {"records", run.records.size()},
                         {"run", identity}};
  return WriteEvalFolder(out, std::move(run), {{"shard.json", manifest.dump(2) + "\n"}});
}

MergeResult MergeEvalShards(const fs::path& out, const std::vector<fs::path>& shard_dirs) {
  if (shard_dirs.empty()) ThrowInputError("merge: no shard folders given");
  for (const fs::path& dir : shard_dirs)
    if (SamePath(dir, out))
      ThrowInputError("{}: the output folder is one of the shards; choose another", out.string());
  CheckEvalOutput(out);

  std::vector<ShardFolder> shards;
  std::map<int, fs::path> by_index;
  for (const fs::path& dir : shard_dirs) {
    shards.push_back(ReadShardFolder(dir));
    const ShardFolder& s = shards.back();
    if (shards.size() > 1) CheckSameRun(shards.front(), s);
    const auto [it, fresh] = by_index.emplace(s.shard.index, dir);
    if (!fresh)
      ThrowInputError("{}: shard {} given twice (also {})", dir.string(), s.shard.ToString(),
                      it->second.string());
  }
  const int count = shards.front().shard.count;
  // Names the first few missing shards only: shard_count comes from a file
  // and may be 2^31 - 1.
  if (by_index.size() < static_cast<size_t>(count)) {
    const size_t absent = count - by_index.size();
    std::vector<std::string> missing;
    for (int i = 0; i < count && missing.size() < 8; ++i)
      if (!by_index.count(i)) missing.push_back(Shard{i, count}.ToString());
    ThrowInputError("merge: shard{} {}{} missing (got {} of {} folders)", absent > 1 ? "s" : "",
                    fmt::join(missing, ", "), absent > missing.size() ? ", ..." : "", shards.size(),
                    count);
  }

  EvalRun merged;
  merged.frames_total = shards.front().manifest["frames_total"];
  merged.shard = {0, 1};
  const report::RunInfo& first = shards.front().info;
  merged.info.suite = first.suite;
  merged.info.seed = first.seed;
  merged.info.estimator = first.estimator;
  merged.info.commit = first.commit;
  merged.info.num_frames = merged.frames_total;
  double wall_s = 0;
  for (ShardFolder& s : shards) {
    for (const auto& [k, v] : s.info.timing)
      if (k.size() > 2 && k.compare(k.size() - 2, 2, "_s") == 0) merged.info.timing[k] += v;
    wall_s += s.info.timing.count("run_wall_s") ? s.info.timing.at("run_wall_s") : 0.0;
    for (eval::Record& r : s.records) merged.records.push_back(std::move(r));
  }
  merged.info.timing.erase("summary_s");  // WriteEvalFolder measures the merge's own
  // Each frame's records come from one shard in their order, so a stable sort by
  // frame restores the unsharded run's order exactly.
  std::stable_sort(merged.records.begin(), merged.records.end(),
                   [](const eval::Record& a, const eval::Record& b) { return a.frame < b.frame; });
  merged.info.timing["objects_per_s"] = merged.records.size() / std::max(wall_s, 1e-9);
  merged.info.timing["threads"] = first.timing.count("threads") ? first.timing.at("threads") : 0;
  merged.info.timing["shards"] = count;

  MergeResult result;
  result.shards = count;
  result.frames = merged.frames_total;
  result.records = merged.records.size();
  result.summary = WriteEvalFolder(out, std::move(merged));
  return result;
}

}  // namespace rbpsim::harness
