#pragma once
// The schema of log.csv, the per-step log of `rbpsim train`: its one owner.
// pose/trainer.cc writes it and reads it back on --resume,
// report/train_report.cc plots it; torch-free so that the report reads it
// without src/pose.
//
// One header line, then one row per step:
//   kLeadingColumns, the run's weighted loss terms (pose/losses.cc names, in
//   the order of the first step), kTrailingColumns.

#include <algorithm>
#include <array>
#include <string>
#include <vector>

namespace rbpsim::train_log {

/// The step (1-based), its learning rate and its total loss.
inline constexpr std::array<const char*, 3> kLeadingColumns = {"iter", "lr", "total"};

/// After the loss terms: the gradient norm before clipping, seconds of the
/// step and of its forward, backward and optimizer parts, seconds waiting for
/// the batch, 1 when the step was skipped (non-finite loss or gradient), the
/// validation errors (empty between validations) and seconds since the run
/// (or its resume) started.
inline constexpr std::array<const char*, 11> kTrailingColumns = {
    "grad_norm", "step_s",      "forward_s",    "backward_s",  "optim_s",  "data_wait_s",
    "skipped",   "val_rot_deg", "val_trans_cm", "val_size_cm", "elapsed_s"};

/// True for a column that is neither a leading nor a trailing one: a loss
/// term. (Logs written before some trailing columns existed still read.)
inline bool IsLossTerm(const std::string& column) {
  auto is = [&column](const char* name) { return column == name; };
  return std::none_of(kLeadingColumns.begin(), kLeadingColumns.end(), is) &&
         std::none_of(kTrailingColumns.begin(), kTrailingColumns.end(), is);
}

/// The loss terms among a header's columns, in header order.
inline std::vector<std::string> LossTerms(const std::vector<std::string>& columns) {
  std::vector<std::string> terms;
  for (const std::string& c : columns) {
    if (IsLossTerm(c)) terms.push_back(c);
  }
  return terms;
}

/// The header line, '\n' included, of a log with these loss terms.
inline std::string HeaderLine(const std::vector<std::string>& terms) {
  std::string line;
  auto add = [&line](const std::string& name) {
    if (!line.empty()) line += ',';
    line += name;
  };
  for (const char* c : kLeadingColumns) add(c);
  for (const std::string& t : terms) add(t);
  for (const char* c : kTrailingColumns) add(c);
  return line + "\n";
}

}  // namespace rbpsim::train_log
