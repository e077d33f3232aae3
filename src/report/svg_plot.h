#pragma once
// Static SVG line plots for the HTML report (html_report.h): one <svg> element
// holding one or more panels side by side and a shared legend, no scripts, every
// text escaped. Data coordinates go in; the SVG's y axis grows downward, which
// only this file needs to know.

#include <string>
#include <string_view>
#include <vector>

namespace rbpsim::report {

/// Escapes & < > " ' for XML/HTML text and attribute values.
std::string EscapeXml(std::string_view text);

/// A number for people: at most `decimals` decimals, trailing zeros dropped
/// ("2", "0.5", "12.35"); "-" for NaN, "inf"/"-inf" for infinities.
std::string FormatValue(double value, int decimals = 2);

/// "Nice" tick values (1, 2, 2.5, 5 x 10^k steps) covering [lo, hi] with about
/// `target` intervals; the first tick is <= lo and the last >= hi.
std::vector<double> NiceTicks(double lo, double hi, int target = 5);

struct PlotSeries {
  std::string name;               ///< legend text
  std::string color = "#333333";  ///< CSS colour
  std::vector<double> x, y;       ///< same length; a non-finite y breaks the line
  double width = 1.6;             ///< stroke width, px
  double opacity = 1.0;           ///< < 1 pushes a series into the background
  bool dashed = false;
  bool markers = true;  ///< a dot at every point
  bool step = false;    ///< step line (x_i, y_i) -> (x_{i+1}, y_i), e.g. for CDFs
  /// Interval of each point (same length as y, or empty = none); non-finite
  /// entries are skipped. Drawn as a translucent band under the line when `band`,
  /// else as an error bar with caps at each point.
  std::vector<double> y_low = {}, y_high = {};
  bool band = false;
};

struct PlotAxis {
  std::string label;
  /// Range in data units; when min >= max it comes from the data (NiceTicks).
  double min = 0.0, max = 0.0;
  /// Non-empty: a categorical axis, point i sits at x = i with this tick label.
  std::vector<std::string> categories;
  std::string tick_suffix;  ///< appended to numeric tick labels, e.g. "%"
};

struct PlotPanel {
  std::string title;
  PlotAxis x, y;
  std::vector<PlotSeries> series;
  std::vector<double> x_refs;  ///< dashed vertical reference lines (e.g. thresholds)
};

struct PlotLayout {
  int panel_width = 400;   ///< px, each panel including its margins
  int panel_height = 270;  ///< px, without the legend
  bool legend = true;      ///< legend of the first panel's series, below the panels
};

/// One <svg> element (no XML prolog, for inline use in HTML). `label` becomes its
/// <title> and aria-label.
std::string PlotSvg(const std::vector<PlotPanel>& panels, std::string_view label,
                    const PlotLayout& layout = {});

}  // namespace rbpsim::report
