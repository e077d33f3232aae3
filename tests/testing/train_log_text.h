#pragma once
// log.csv of `rbpsim train` (core/train_log.h) without its timing columns:
// the columns whose names end in "_s" (step_s ... elapsed_s) are wall times,
// the only ones that differ between two runs of the same options and seed.
// Comparisons of a resumed or requeued run with an uninterrupted one compare
// these, so every loss, learning rate and validation value still must match.

#include <sstream>
#include <string>
#include <vector>

namespace rbpsim::testing {

/// The lines of `csv` (header included), each without its timing cells,
/// the kept cells joined by ','.
inline std::vector<std::string> LogWithoutTimings(const std::string& csv) {
  std::istringstream in(csv);
  std::vector<std::string> lines;
  std::vector<bool> keep;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (keep.empty()) {
      for (const std::string& name : cells)
        keep.push_back(name.size() < 2 || name.compare(name.size() - 2, 2, "_s") != 0);
    }
    std::string kept;
    for (size_t i = 0; i < cells.size() && i < keep.size(); ++i) {
      if (keep[i]) kept += (kept.empty() ? "" : ",") + cells[i];
    }
    lines.push_back(kept);
  }
  return lines;
}

}  // namespace rbpsim::testing
