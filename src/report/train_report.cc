#include "report/train_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/train_log.h"
#include "report/html_report.h"
#include "report/svg_plot.h"

namespace rbpsim::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Loss groups of Eq. 9 by term name (pose/losses.cc); unknown terms go to "other".
std::string TermGroup(const std::string& term) {
  static const std::set<std::string> shape = {"corr", "cd", "entropy", "deform"};
  static const std::set<std::string> face = {"sprv_data", "sprv_reg", "point_mask"};
  if (shape.count(term)) return "shape (L_shape)";
  if (face.count(term)) return "SPRV (L_SPRV)";
  if (term == "con") return "consistency (L_con)";
  return "pose (L_pose)";
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// Trailing mean over the last `w` finite values.
std::vector<double> MovingMean(const std::vector<double>& v, size_t w) {
  std::vector<double> out(v.size(), kNaN);
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    if (std::isfinite(v[i])) sum += v[i], ++n;
    if (i >= w && std::isfinite(v[i - w])) sum -= v[i - w], --n;
    if (n > 0) out[i] = sum / static_cast<double>(n);
  }
  return out;
}

// The rows where `y` is finite (validation columns are logged every val_every steps).
PlotSeries Sparse(const std::string& name, const std::string& color, const std::vector<double>& x,
                  const std::vector<double>& y) {
  PlotSeries s;
  s.name = name;
  s.color = color;
  for (size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(y[i])) s.x.push_back(x[i]), s.y.push_back(y[i]);
  }
  s.markers = s.x.size() < 60;
  return s;
}

PlotSeries Dense(const std::string& name, const std::string& color, const std::vector<double>& x,
                 const std::vector<double>& y) {
  PlotSeries s;
  s.name = name;
  s.color = color;
  s.x = x;
  s.y = y;
  s.markers = false;
  return s;
}

// The y range of a loss panel: 0 to the 99th percentile of its finite values (the
// first steps' losses would otherwise flatten everything after them).
double RobustMax(const std::vector<PlotSeries>& series) {
  std::vector<double> all;
  for (const auto& s : series)
    for (double y : s.y)
      if (std::isfinite(y)) all.push_back(y);
  if (all.empty()) return 1.0;
  std::sort(all.begin(), all.end());
  const double hi = all[static_cast<size_t>(0.99 * static_cast<double>(all.size() - 1))];
  return hi > 0 ? hi * 1.05 : 1.0;
}

PlotPanel Panel(const std::string& title, const std::string& y_label,
                std::vector<PlotSeries> series, bool robust_range) {
  PlotPanel p;
  p.title = title;
  p.x.label = "iteration";
  p.y.label = y_label;
  if (robust_range) {
    p.y.min = 0;
    p.y.max = RobustMax(series);
  }
  p.series = std::move(series);
  return p;
}

constexpr const char* kPalette[] = {"#4e79a7", "#f28e2b", "#59a14f", "#e15759",
                                    "#b07aa1", "#9c755f", "#76b7b2", "#edc948"};

}  // namespace

int TrainLog::Column(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

std::vector<double> TrainLog::Values(const std::string& name) const {
  const int c = Column(name);
  std::vector<double> v(rows.size(), kNaN);
  if (c < 0) return v;
  for (size_t i = 0; i < rows.size(); ++i) v[i] = rows[i][c];
  return v;
}

TrainLog ReadTrainLog(const fs::path& csv) {
  std::error_code ec;
  if (!fs::is_regular_file(csv, ec))
    ThrowInputError("{}: missing (is {} an rbpsim train run folder?)", csv.string(),
                    csv.parent_path().string());
  std::stringstream in(ReadFile(csv));
  TrainLog log;
  std::string line;
  if (!std::getline(in, line)) ThrowInputError("{}: empty file", csv.string());
  log.columns = SplitCsv(line);
  for (const char* required : {"iter", "total"}) {
    if (log.Column(required) < 0)
      ThrowInputError("{}: no \"{}\" column in the header", csv.string(), required);
  }
  const int iter_column = log.Column("iter");
  for (int line_no = 2; std::getline(in, line); ++line_no) {
    if (line.empty()) continue;
    const auto cells = SplitCsv(line);
    if (cells.size() != log.columns.size())
      ThrowInputError("{}:{}: {} cells, the header has {}", csv.string(), line_no, cells.size(),
                      log.columns.size());
    std::vector<double> row(cells.size(), kNaN);
    for (size_t c = 0; c < cells.size(); ++c) {
      if (cells[c].empty()) continue;
      char* end = nullptr;
      row[c] = std::strtod(cells[c].c_str(), &end);
      if (end != cells[c].c_str() + cells[c].size())
        ThrowInputError("{}:{}: column {}: \"{}\" is not a number", csv.string(), line_no,
                        log.columns[c], cells[c]);
    }
    // The step number is used as an integer (window bounds): it must be one.
    // (A NaN or 1e300 here was undefined behaviour when cast; found by fuzz_eval_folder.)
    const double iter = row[iter_column];
    if (!(iter >= 0 && iter <= 1e15 && iter == std::floor(iter)))
      ThrowInputError("{}:{}: column iter: \"{}\" is not a step number (a whole number >= 0)",
                      csv.string(), line_no, cells[iter_column]);
    log.rows.push_back(std::move(row));
  }
  return log;
}

std::vector<TrainWindow> SummariseTrainLog(const TrainLog& log, int64_t window) {
  RBPSIM_CHECK_GE(window, 1);
  const auto iter = log.Values("iter"), total = log.Values("total"), step = log.Values("step_s"),
             elapsed = log.Values("elapsed_s"), rot = log.Values("val_rot_deg"),
             trans = log.Values("val_trans_cm"), size = log.Values("val_size_cm");
  std::vector<TrainWindow> out;
  const size_t n = log.rows.size(), w = static_cast<size_t>(window);
  for (size_t start = 0; start < n; start += w) {
    const size_t end = std::min(n, start + w);
    TrainWindow tw;
    tw.first_iter = static_cast<int64_t>(iter[start]);
    tw.last_iter = static_cast<int64_t>(iter[end - 1]);
    double sum = 0;
    size_t count = 0;
    std::vector<double> steps;
    tw.val_rot_deg = tw.val_trans_cm = tw.val_size_cm = kNaN;
    for (size_t i = start; i < end; ++i) {
      if (std::isfinite(total[i])) sum += total[i], ++count;
      if (std::isfinite(step[i])) steps.push_back(step[i]);
      if (std::isfinite(rot[i])) {
        tw.val_rot_deg = rot[i];
        tw.val_trans_cm = trans[i];
        tw.val_size_cm = size[i];
      }
    }
    tw.mean_total = count ? sum / static_cast<double>(count) : kNaN;
    if (!steps.empty()) {
      std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
      tw.median_step_s = steps[steps.size() / 2];
    } else {
      tw.median_step_s = kNaN;
    }
    tw.elapsed_s = elapsed[end - 1];
    out.push_back(tw);
  }
  return out;
}

std::string TrainSummaryMarkdown(const std::vector<TrainWindow>& windows) {
  std::string o =
      "| iterations | elapsed min | mean loss | median step s | val rot ° | val trans cm | val "
      "size "
      "cm |\n|---|---|---|---|---|---|---|\n";
  for (const auto& w : windows) {
    o += fmt::format("| {}–{} | {} | {} | {} | {} | {} | {} |\n", w.first_iter, w.last_iter,
                     FormatValue(w.elapsed_s / 60.0, 1), FormatValue(w.mean_total, 3),
                     FormatValue(w.median_step_s, 2), FormatValue(w.val_rot_deg, 1),
                     FormatValue(w.val_trans_cm, 2), FormatValue(w.val_size_cm, 2));
  }
  return o;
}

std::string BuildTrainReport(const TrainLog& log, const std::string& title,
                             const std::string& options_json, int64_t window) {
  const auto iter = log.Values("iter");
  const size_t smooth = std::max<size_t>(5, log.rows.size() / 60);

  // Loss: per step (faint) and its moving mean; then the moving mean per Eq. 9 group.
  std::vector<PlotSeries> total;
  total.push_back(Dense("per step", "#9ca3af", iter, log.Values("total")));
  total.back().opacity = 0.5;
  total.back().width = 1.0;
  total.push_back(Dense(fmt::format("{}-step mean", smooth), "#111827", iter,
                        MovingMean(log.Values("total"), smooth)));
  std::vector<std::string> groups;
  std::vector<std::vector<double>> group_sum;
  for (const auto& name : log.columns) {
    if (!train_log::IsLossTerm(name)) continue;
    const std::string g = TermGroup(name);
    auto it = std::find(groups.begin(), groups.end(), g);
    if (it == groups.end()) {
      groups.push_back(g);
      group_sum.emplace_back(log.rows.size(), 0.0);
      it = groups.end() - 1;
    }
    const auto v = log.Values(name);
    auto& sum = group_sum[it - groups.begin()];
    for (size_t i = 0; i < v.size(); ++i) sum[i] += std::isfinite(v[i]) ? v[i] : 0.0;
  }
  std::vector<PlotSeries> group_series;
  for (size_t g = 0; g < groups.size(); ++g)
    group_series.push_back(
        Dense(groups[g], kPalette[g % 8], iter, MovingMean(group_sum[g], smooth)));

  std::vector<PlotSeries> rot = {Sparse("rotation", kPalette[3], iter, log.Values("val_rot_deg"))};
  std::vector<PlotSeries> cm = {
      Sparse("translation", kPalette[0], iter, log.Values("val_trans_cm")),
      Sparse("size", kPalette[2], iter, log.Values("val_size_cm"))};
  std::vector<PlotSeries> timing = {
      Dense("step", kPalette[0], iter, MovingMean(log.Values("step_s"), smooth)),
      Dense("waiting for data", kPalette[1], iter, MovingMean(log.Values("data_wait_s"), smooth))};
  // The learning rate relative to its peak (ticks of 1e-4 would all read "0").
  auto lr_values = log.Values("lr");
  double peak = 0;
  for (double v : lr_values)
    if (std::isfinite(v)) peak = std::max(peak, v);
  if (peak > 0)
    for (double& v : lr_values) v /= peak;
  std::vector<PlotSeries> lr = {Dense("learning rate ÷ peak", kPalette[4], iter, lr_values)};

  PlotLayout wide;
  wide.panel_width = 460;
  std::string o =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  o += fmt::format("<title>rbpsim training: {}</title>\n", EscapeXml(title));
  o += fmt::format("<style>{}</style>\n</head>\n<body>\n<main>\n", ReportCss());
  o += fmt::format("<h1>Training run {}</h1>\n", EscapeXml(title));
  const auto windows = SummariseTrainLog(log, window);
  if (!windows.empty()) {
    const auto& last = windows.back();
    o += fmt::format(
        "<p class=\"note\">{} logged steps, up to iteration {}; {} min of wall time. Losses are "
        "the weighted terms of Eq. 9 as log.csv has them; validation errors are on the run's "
        "fixed validation batch.</p>\n",
        log.rows.size(), last.last_iter, FormatValue(last.elapsed_s / 60.0, 1));
  }
  o += "<section>\n<h2>Loss</h2>\n<div class=\"plot\">";
  o += PlotSvg({Panel("total loss", "loss", total, true)}, "total loss", wide);
  o += PlotSvg({Panel("loss by group (moving mean)", "loss", group_series, true)}, "loss groups",
               wide);
  o += "</div>\n</section>\n<section>\n<h2>Validation errors</h2>\n<div class=\"plot\">";
  o += PlotSvg({Panel("rotation error", "degrees", rot, true)}, "rotation error", wide);
  o += PlotSvg({Panel("translation and size error", "cm", cm, true)}, "translation error", wide);
  o += "</div>\n</section>\n<section>\n<h2>Schedule and speed</h2>\n<div class=\"plot\">";
  o += PlotSvg(
      {Panel(fmt::format("learning rate (peak {})", FormatValue(peak, 6)), "lr ÷ peak", lr, false)},
      "learning rate", wide);
  o += PlotSvg({Panel("seconds per step (moving mean)", "s", timing, true)}, "step time", wide);
  o += "</div>\n</section>\n<section>\n<h2>Summary</h2>\n<table>\n<thead><tr>";
  for (const char* h : {"iterations", "elapsed min", "mean loss", "median step s", "val rot °",
                        "val trans cm", "val size cm"})
    o += fmt::format("<th>{}</th>", h);
  o += "</tr></thead>\n<tbody>\n";
  for (const auto& w : windows) {
    o += fmt::format(
        "<tr><td class=\"num\">{}–{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
        "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
        "<td class=\"num\">{}</td></tr>\n",
        w.first_iter, w.last_iter, FormatValue(w.elapsed_s / 60.0, 1), FormatValue(w.mean_total, 3),
        FormatValue(w.median_step_s, 2), FormatValue(w.val_rot_deg, 1),
        FormatValue(w.val_trans_cm, 2), FormatValue(w.val_size_cm, 2));
  }
  o += "</tbody>\n</table>\n</section>\n";
  if (!options_json.empty())
    o += fmt::format("<section>\n<h2>Options</h2>\n<pre><code>{}</code></pre>\n</section>\n",
                     EscapeXml(options_json));
  o += "<footer>Written by <code>rbpsim report</code> from log.csv.</footer>\n";
  o += "</main>\n</body>\n</html>\n";
  return o;
}

std::vector<TrainWindow> WriteTrainReport(const fs::path& run_dir, const fs::path& out,
                                          int64_t window) {
  if (window < 1) ThrowInputError("--window must be >= 1, got {}", window);
  const TrainLog log = ReadTrainLog(run_dir / "log.csv");
  if (log.rows.empty()) ThrowInputError("{}: no steps logged yet", (run_dir / "log.csv").string());
  std::error_code ec;
  const fs::path options = run_dir / "options.json";
  const std::string options_json = fs::is_regular_file(options, ec) ? ReadFile(options) : "";
  fs::path name = run_dir.lexically_normal();
  if (name.filename().empty()) name = name.parent_path();  // "out/run/"
  const std::string title = name.filename().string();
  WriteFileAtomic(
      out, BuildTrainReport(log, title.empty() ? run_dir.string() : title, options_json, window));
  return SummariseTrainLog(log, window);
}

}  // namespace rbpsim::report
