#pragma once
// records.jsonl / records.csv text without each object's latency_ms: the one
// field that differs between two runs of the same suite and seed (a wall time).
// Byte comparisons of two runs' records (shards merged vs unsharded, killed and
// rerun vs uninterrupted) compare these, so every other byte still must match.
// Each line must hold the field exactly once: a file without it fails the
// comparison instead of silently passing.

#include <regex>
#include <sstream>
#include <string>

namespace rbpsim::testing {

/// records.jsonl with `"latency_ms":VALUE,` cut out of every line; a line
/// without it becomes "<no latency_ms>" so that the comparison fails.
inline std::string JsonlWithoutLatency(const std::string& jsonl) {
  static const std::regex field(R"re("latency_ms":(null|[-+0-9.eE]+),?)re");
  std::istringstream in(jsonl);
  std::string line, out;
  while (std::getline(in, line)) {
    std::string cut = std::regex_replace(line, field, "", std::regex_constants::format_first_only);
    if (cut.size() == line.size()) cut = "<no latency_ms>";
    out += cut + "\n";
  }
  return out;
}

/// records.csv without its last column (latency_ms, a number or empty); a file
/// whose header does not end in it becomes "<no latency_ms>".
inline std::string CsvWithoutLatency(const std::string& csv) {
  const std::string column = ",latency_ms";
  const size_t header_end = csv.find('\n');
  if (header_end == std::string::npos || header_end < column.size() ||
      csv.compare(header_end - column.size(), column.size(), column) != 0)
    return "<no latency_ms>";
  std::istringstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

}  // namespace rbpsim::testing
