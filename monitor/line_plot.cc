#include "monitor/line_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "monitor/svg.h"

namespace flotilla::monitor {

namespace {

constexpr double kPanelW = 440, kPanelH = 340, kLeft = 84, kRight = 20, kTop = 40, kBottom = 56;
constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};

std::string Label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::string LinePlotSvg(const std::string& title, const std::string& x_label, const std::vector<Panel>& panels) {
  const double width = kPanelW * std::max<size_t>(1, panels.size());
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + SvgNum(width) + "\" height=\"" +
                    SvgNum(kPanelH) + "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg += "<text x=\"" + SvgNum(width / 2) + "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" + SvgEscape(title) + "</text>\n";
  for (size_t p = 0; p < panels.size(); ++p) {
    const Panel& panel = panels[p];
    double x0 = 1e300, x1 = -1e300, y1 = 0;
    for (const auto& s : panel.series) {
      for (auto [x, y] : s.points) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y1 = std::max(y1, y);
      }
    }
    if (x0 > x1) x0 = 0, x1 = 1;
    if (x1 == x0) x1 = x0 + 1;
    if (y1 <= 0) y1 = 1;
    // A round step for about five intervals, and the top on a step.
    const double raw = y1 * 1.05 / 5, mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = 10 * mag;
    for (double m : {1.0, 2.0, 2.5, 5.0}) {
      if (raw <= m * mag) {
        step = m * mag;
        break;
      }
    }
    const int ticks = static_cast<int>(std::ceil(y1 * 1.05 / step));
    y1 = step * ticks;
    const double ox = kPanelW * static_cast<double>(p) + kLeft, pw = kPanelW - kLeft - kRight, ph = kPanelH - kTop - kBottom;
    auto X = [&](double v) { return ox + pw * (v - x0) / (x1 - x0); };
    auto Y = [&](double v) { return kTop + ph * (1 - v / y1); };
    // Five intervals on x, `ticks` on y: each tick drawn once.
    for (int i = 0; i <= 5; ++i) {
      const double xv = x0 + (x1 - x0) * i / 5;
      svg += "<line x1=\"" + SvgNum(X(xv)) + "\" y1=\"" + SvgNum(kTop) + "\" x2=\"" + SvgNum(X(xv)) + "\" y2=\"" + SvgNum(kTop + ph) +
             "\" stroke=\"#eee\"/>\n<text x=\"" + SvgNum(X(xv)) + "\" y=\"" + SvgNum(kTop + ph + 18) +
             "\" text-anchor=\"middle\">" + Label(std::round(xv * 1000) / 1000) + "</text>\n";
    }
    for (int i = 0; i <= ticks; ++i) {
      const double yv = step * i;
      svg += "<line x1=\"" + SvgNum(ox) + "\" y1=\"" + SvgNum(Y(yv)) + "\" x2=\"" + SvgNum(ox + pw) + "\" y2=\"" + SvgNum(Y(yv)) +
             "\" stroke=\"#eee\"/>\n<text x=\"" + SvgNum(ox - 6) + "\" y=\"" + SvgNum(Y(yv) + 4) + "\" text-anchor=\"end\">" +
             Label(yv) + "</text>\n";
    }
    svg += "<rect x=\"" + SvgNum(ox) + "\" y=\"" + SvgNum(kTop) + "\" width=\"" + SvgNum(pw) + "\" height=\"" + SvgNum(ph) +
           "\" fill=\"none\" stroke=\"#444\"/>\n";
    svg += "<text x=\"" + SvgNum(ox + pw / 2) + "\" y=\"" + SvgNum(kPanelH - 14) + "\" text-anchor=\"middle\">" + SvgEscape(x_label) +
           "</text>\n<text transform=\"translate(" + SvgNum(ox - 66) + "," + SvgNum(kTop + ph / 2) +
           ") rotate(-90)\" text-anchor=\"middle\">" + SvgEscape(panel.y_label) + "</text>\n";
    for (size_t i = 0; i < panel.series.size(); ++i) {
      const auto& s = panel.series[i];
      std::string line = "<polyline fill=\"none\" stroke=\"" + std::string(kColours[i % 6]) + "\" stroke-width=\"2\" points=\"";
      for (auto [x, y] : s.points) line += SvgNum(X(x)) + "," + SvgNum(Y(y)) + " ";
      svg += line + "\"/>\n";
      for (auto [x, y] : s.markers ? s.points : std::vector<std::pair<double, double>>{}) {
        svg += "<circle cx=\"" + SvgNum(X(x)) + "\" cy=\"" + SvgNum(Y(y)) + "\" r=\"3\" fill=\"" + kColours[i % 6] + "\"/>\n";
      }
      svg += "<text x=\"" + SvgNum(ox + 8) + "\" y=\"" + SvgNum(kTop + 16 + 16 * static_cast<double>(i)) + "\" fill=\"" +
             kColours[i % 6] + "\">" + SvgEscape(s.name) + "</text>\n";
    }
  }
  return svg + "</svg>\n";
}

}  // namespace flotilla::monitor
