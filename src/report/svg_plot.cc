#include "report/svg_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace rbpsim::report {
namespace {

// Panel margins (px): room for tick labels left and below, the title on top.
constexpr double kLeft = 54, kRight = 16, kTop = 30, kBottom = 46;
constexpr double kLegendRow = 20;
constexpr const char* kFont =
    "-apple-system,BlinkMacSystemFont,'Segoe UI',Helvetica,Arial,sans-serif";

std::string Px(double v) { return fmt::format("{:.1f}", v); }

std::string Opacity(const PlotSeries& s) {
  return s.opacity < 1.0 ? fmt::format(" opacity=\"{:.2f}\"", std::max(s.opacity, 0.0)) : "";
}

// Width of `text` at 12 px in a proportional sans font, roughly (legend wrapping).
double TextWidth(std::string_view text) { return 6.6 * static_cast<double>(text.size()); }

struct Range {
  double lo = 0.0, hi = 1.0;
  std::vector<double> ticks;
};

Range AxisRange(const PlotAxis& axis, const std::vector<double>& data) {
  Range r;
  if (!axis.categories.empty()) {
    r.lo = -0.5;
    r.hi = static_cast<double>(axis.categories.size()) - 0.5;
    for (size_t i = 0; i < axis.categories.size(); ++i) r.ticks.push_back(static_cast<double>(i));
    return r;
  }
  if (axis.min < axis.max) {
    r.lo = axis.min;
    r.hi = axis.max;
    for (double t : NiceTicks(r.lo, r.hi))
      if (t >= r.lo - 1e-9 * (r.hi - r.lo) && t <= r.hi + 1e-9 * (r.hi - r.lo))
        r.ticks.push_back(t);
    return r;
  }
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : data)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!std::isfinite(lo)) {
    lo = 0.0;
    hi = 1.0;
  }
  if (hi - lo < 1e-12) {
    lo -= 0.5;
    hi += 0.5;
  }
  r.ticks = NiceTicks(lo, hi);
  r.lo = r.ticks.front();
  r.hi = r.ticks.back();
  return r;
}

std::string TickLabel(const PlotAxis& axis, double value) {
  if (!axis.categories.empty()) {
    const auto i = static_cast<size_t>(std::lround(value));
    return i < axis.categories.size() ? axis.categories[i] : "";
  }
  return FormatValue(value, 3) + axis.tick_suffix;
}

void AppendPanel(const PlotPanel& panel, double x0, const PlotLayout& layout, std::string* out) {
  std::vector<double> xs, ys;
  for (const PlotSeries& s : panel.series) {
    xs.insert(xs.end(), s.x.begin(), s.x.end());
    ys.insert(ys.end(), s.y.begin(), s.y.end());
  }
  const Range rx = AxisRange(panel.x, xs), ry = AxisRange(panel.y, ys);
  const double left = x0 + kLeft, right = x0 + layout.panel_width - kRight;
  const double top = kTop, bottom = layout.panel_height - kBottom;
  auto sx = [&](double v) { return left + (v - rx.lo) / (rx.hi - rx.lo) * (right - left); };
  auto sy = [&](double v) { return bottom - (v - ry.lo) / (ry.hi - ry.lo) * (bottom - top); };
  auto inside_x = [&](double v) { return v >= rx.lo - 1e-9 && v <= rx.hi + 1e-9; };

  std::string& o = *out;
  o += fmt::format(
      "<g class=\"panel\">\n<text x=\"{}\" y=\"{}\" font-size=\"13\" "
      "font-weight=\"600\" fill=\"#1f2937\">{}</text>\n",
      Px(left), Px(top - 12), EscapeXml(panel.title));
  o += fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#ffffff\" "
      "stroke=\"#d1d5db\"/>\n",
      Px(left), Px(top), Px(right - left), Px(bottom - top));
  // Grid lines and tick labels.
  for (double t : ry.ticks) {
    const double y = sy(t);
    o += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#eef0f3\"/>\n",
                     Px(left), Px(y), Px(right), Px(y));
    o += fmt::format(
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#4b5563\" "
        "text-anchor=\"end\">{}</text>\n",
        Px(left - 6), Px(y + 4), EscapeXml(TickLabel(panel.y, t)));
  }
  for (double t : rx.ticks) {
    const double x = sx(t);
    o += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#eef0f3\"/>\n", Px(x),
                     Px(top), Px(x), Px(bottom));
    o += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#9ca3af\"/>\n", Px(x),
                     Px(bottom), Px(x), Px(bottom + 4));
    o += fmt::format(
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#4b5563\" "
        "text-anchor=\"middle\">{}</text>\n",
        Px(x), Px(bottom + 16), EscapeXml(TickLabel(panel.x, t)));
  }
  for (double t : panel.x_refs) {
    if (!inside_x(t)) continue;
    o += fmt::format(
        "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#9ca3af\" "
        "stroke-dasharray=\"3 3\"/>\n",
        Px(sx(t)), Px(top), Px(bottom));
  }
  o += fmt::format(
      "<text x=\"{}\" y=\"{}\" font-size=\"12\" fill=\"#374151\" "
      "text-anchor=\"middle\">{}</text>\n",
      Px((left + right) / 2), Px(bottom + 36), EscapeXml(panel.x.label));
  o += fmt::format(
      "<text transform=\"translate({} {}) rotate(-90)\" font-size=\"12\" "
      "fill=\"#374151\" text-anchor=\"middle\">{}</text>\n",
      Px(x0 + 14), Px((top + bottom) / 2), EscapeXml(panel.y.label));

  // Series, clipped to the plot rectangle by clamping (no clipPath ids to collide).
  auto clamp_y = [&](double y) { return std::clamp(y, top, bottom); };
  // Intervals first, so that every line is drawn over every band.
  for (const PlotSeries& s : panel.series) {
    const size_t n = std::min({s.x.size(), s.y_low.size(), s.y_high.size()});
    auto ok = [&](size_t i) {
      return std::isfinite(s.x[i]) && std::isfinite(s.y_low[i]) && std::isfinite(s.y_high[i]) &&
             inside_x(s.x[i]);
    };
    if (s.band) {
      // One polygon per run of finite intervals: along the upper edge, back along the lower.
      for (size_t i = 0; i < n;) {
        if (!ok(i)) {
          ++i;
          continue;
        }
        size_t j = i;
        while (j < n && ok(j)) ++j;
        std::string points;
        for (size_t k = i; k < j; ++k)
          points += fmt::format("{}{},{}", k == i ? "" : " ", Px(sx(s.x[k])),
                                Px(clamp_y(sy(s.y_high[k]))));
        for (size_t k = j; k-- > i;)
          points += fmt::format(" {},{}", Px(sx(s.x[k])), Px(clamp_y(sy(s.y_low[k]))));
        o += fmt::format(
            "<polygon class=\"ci-band\" fill=\"{}\" fill-opacity=\"{}\" stroke=\"none\" "
            "points=\"{}\"/>\n",
            EscapeXml(s.color), Px(0.16 * s.opacity), points);
        i = j;
      }
      continue;
    }
    for (size_t i = 0; i < n; ++i) {
      if (!ok(i)) continue;
      const double px = sx(s.x[i]), lo = clamp_y(sy(s.y_low[i])), hi = clamp_y(sy(s.y_high[i]));
      o += fmt::format(
          "<path class=\"ci-bar\" d=\"M{0},{1}V{2}M{3},{1}H{4}M{3},{2}H{4}\" stroke=\"{5}\" "
          "stroke-width=\"1\" fill=\"none\"{6}/>\n",
          Px(px), Px(lo), Px(hi), Px(px - 3), Px(px + 3), EscapeXml(s.color), Opacity(s));
    }
  }
  for (const PlotSeries& s : panel.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    std::string points;
    auto flush = [&] {
      if (points.empty()) return;
      o += fmt::format(
          "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"{}{} "
          "stroke-linejoin=\"round\" points=\"{}\"/>\n",
          EscapeXml(s.color), Px(s.width), s.dashed ? " stroke-dasharray=\"6 4\"" : "", Opacity(s),
          points);
      points.clear();
    };
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || !inside_x(s.x[i])) {
        flush();
        continue;
      }
      const double px = sx(s.x[i]), py = clamp_y(sy(s.y[i]));
      if (s.step && !points.empty()) {
        // Horizontal run at the previous level, then the jump.
        const double prev_y = clamp_y(sy(s.y[i - 1]));
        points += fmt::format(" {},{}", Px(px), Px(prev_y));
      }
      points += fmt::format("{}{},{}", points.empty() ? "" : " ", Px(px), Px(py));
    }
    flush();
    if (!s.markers) continue;
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || !inside_x(s.x[i])) continue;
      o += fmt::format(
          "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\" stroke=\"#ffffff\" "
          "stroke-width=\"1\"{}/>\n",
          Px(sx(s.x[i])), Px(clamp_y(sy(s.y[i]))), s.width >= 2.5 ? "3.5" : "2.6",
          EscapeXml(s.color), Opacity(s));
    }
  }
  o += "</g>\n";
}

}  // namespace

std::string EscapeXml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string FormatValue(double value, int decimals) {
  if (std::isnan(value)) return "-";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::string s = fmt::format("{:.{}f}", value, std::max(decimals, 0));
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!(hi > lo)) hi = lo + 1.0;
  target = std::max(target, 1);
  const double raw = (hi - lo) / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude * 10;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * magnitude >= raw) {
      step = m * magnitude;
      break;
    }
  }
  const double first = std::floor(lo / step + 1e-9) * step;
  std::vector<double> ticks;
  for (double t = first; ticks.size() < 1000; t += step) {
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
    if (t >= hi - step * 1e-9) break;
  }
  return ticks;
}

std::string PlotSvg(const std::vector<PlotPanel>& panels, std::string_view label,
                    const PlotLayout& layout) {
  const double width = layout.panel_width * std::max<size_t>(panels.size(), 1);
  // Legend: the first panel's series, wrapped into rows.
  struct Item {
    const PlotSeries* series;
    double x, y;
  };
  std::vector<Item> items;
  double legend_height = 0;
  if (layout.legend && !panels.empty() && !panels[0].series.empty()) {
    double x = kLeft, y = layout.panel_height + 6;
    for (const PlotSeries& s : panels[0].series) {
      const double w = 30 + TextWidth(s.name) + 18;
      if (x + w > width - kRight && x > kLeft) {
        x = kLeft;
        y += kLegendRow;
      }
      items.push_back({&s, x, y});
      x += w;
    }
    legend_height = y + kLegendRow - layout.panel_height;
  }
  const double height = layout.panel_height + legend_height;
  std::string o = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" role=\"img\" aria-label=\"{2}\" font-family=\"{3}\">\n"
      "<title>{2}</title>\n",
      Px(width), Px(height), EscapeXml(label), kFont);
  for (size_t i = 0; i < panels.size(); ++i)
    AppendPanel(panels[i], static_cast<double>(i) * layout.panel_width, layout, &o);
  if (!items.empty()) {
    o += "<g class=\"legend\">\n";
    for (const Item& item : items) {
      const PlotSeries& s = *item.series;
      const double cy = item.y + 7;
      o += fmt::format(
          "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" "
          "stroke-width=\"{}\"{}/>\n",
          Px(item.x), Px(cy), Px(item.x + 24), Px(cy), EscapeXml(s.color),
          Px(std::max(s.width, 2.0)), s.dashed ? " stroke-dasharray=\"6 4\"" : "");
      o += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"12\" fill=\"#374151\">{}</text>\n",
                       Px(item.x + 30), Px(cy + 4), EscapeXml(s.name));
    }
    o += "</g>\n";
  }
  o += "</svg>\n";
  return o;
}

}  // namespace rbpsim::report
