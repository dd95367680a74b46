#include "monitor/yield_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "monitor/svg.h"

namespace flotilla::monitor {

namespace {

constexpr double kWidth = 720, kHeight = 440;
constexpr double kLeft = 64, kRight = 24, kTop = 40, kBottom = 56;
constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};

// A round tick spacing giving about `ticks` intervals over [0, span].
double TickStep(double span, int ticks) {
  const double raw = span / ticks;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (raw <= m * mag) return m * mag;
  }
  return 10 * mag;
}

std::string TickLabel(double v) {
  char buf[32];
  if (v >= 1e6 && std::fmod(v, 1e5) == 0) {
    std::snprintf(buf, sizeof buf, "%gM", v / 1e6);
  } else if (v >= 1e3 && std::fmod(v, 100) == 0) {
    std::snprintf(buf, sizeof buf, "%gk", v / 1e3);
  } else {
    std::snprintf(buf, sizeof buf, "%g", v);
  }
  return buf;
}

}  // namespace

std::string YieldPlotSvg(const std::string& title, const std::vector<YieldSeries>& series, int max_yield,
                         const std::string& x_label) {
  double x_max = 1;
  for (const YieldSeries& s : series) {
    if (!s.curve.empty()) x_max = std::max(x_max, static_cast<double>(s.curve.back().step));
  }
  const double y_max = std::max(1, max_yield);
  const double pw = kWidth - kLeft - kRight, ph = kHeight - kTop - kBottom;
  auto X = [&](double v) { return kLeft + pw * v / x_max; };
  auto Y = [&](double v) { return kTop + ph * (1 - v / y_max); };

  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + SvgNum(kWidth) + "\" height=\"" +
                    SvgNum(kHeight) + "\" viewBox=\"0 0 " + SvgNum(kWidth) + " " + SvgNum(kHeight) +
                    "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  svg += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg += "<text x=\"" + SvgNum(kWidth / 2) + "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">" + SvgEscape(title) +
         "</text>\n";
  // Axes, grid and ticks.
  const double xs = TickStep(x_max, 6);
  for (double v = 0; v <= x_max + 1e-9; v += xs) {
    svg += "<line x1=\"" + SvgNum(X(v)) + "\" y1=\"" + SvgNum(kTop) + "\" x2=\"" + SvgNum(X(v)) + "\" y2=\"" +
           SvgNum(kTop + ph) + "\" stroke=\"#eee\"/>\n";
    svg += "<text x=\"" + SvgNum(X(v)) + "\" y=\"" + SvgNum(kTop + ph + 18) + "\" text-anchor=\"middle\">" +
           TickLabel(v) + "</text>\n";
  }
  const double ys = y_max <= 10 ? 1 : TickStep(y_max, 5);
  for (double v = 0; v <= y_max + 1e-9; v += ys) {
    svg += "<line x1=\"" + SvgNum(kLeft) + "\" y1=\"" + SvgNum(Y(v)) + "\" x2=\"" + SvgNum(kLeft + pw) + "\" y2=\"" +
           SvgNum(Y(v)) + "\" stroke=\"#eee\"/>\n";
    svg += "<text x=\"" + SvgNum(kLeft - 8) + "\" y=\"" + SvgNum(Y(v) + 4) + "\" text-anchor=\"end\">" + TickLabel(v) +
           "</text>\n";
  }
  svg += "<rect x=\"" + SvgNum(kLeft) + "\" y=\"" + SvgNum(kTop) + "\" width=\"" + SvgNum(pw) + "\" height=\"" + SvgNum(ph) +
         "\" fill=\"none\" stroke=\"#444\"/>\n";
  svg += "<text x=\"" + SvgNum(kLeft + pw / 2) + "\" y=\"" + SvgNum(kHeight - 14) + "\" text-anchor=\"middle\">" +
         SvgEscape(x_label) + "</text>\n";
  svg += "<text transform=\"translate(18," + SvgNum(kTop + ph / 2) +
         ") rotate(-90)\" text-anchor=\"middle\">yield (finished targets)</text>\n";
  // Bands, then mean curves on top, then the legend.
  for (size_t i = 0; i < series.size(); ++i) {
    const auto& c = series[i].curve;
    if (c.empty()) continue;
    const char* colour = kColours[i % 6];
    std::string band = "<polygon fill=\"" + std::string(colour) + "\" fill-opacity=\"0.15\" stroke=\"none\" points=\"";
    for (const auto& p : c) band += SvgNum(X(static_cast<double>(p.step))) + "," + SvgNum(Y(p.yield.q90)) + " ";
    for (auto it = c.rbegin(); it != c.rend(); ++it) {
      band += SvgNum(X(static_cast<double>(it->step))) + "," + SvgNum(Y(it->yield.q10)) + " ";
    }
    svg += band + "\"/>\n";
  }
  for (size_t i = 0; i < series.size(); ++i) {
    const auto& c = series[i].curve;
    if (c.empty()) continue;
    const char* colour = kColours[i % 6];
    std::string line = "<polyline fill=\"none\" stroke=\"" + std::string(colour) + "\" stroke-width=\"2\" points=\"";
    for (const auto& p : c) line += SvgNum(X(static_cast<double>(p.step))) + "," + SvgNum(Y(p.yield.mean)) + " ";
    svg += line + "\"/>\n";
    // Legend at the bottom right, where yield curves rarely are.
    const double ly = kTop + ph - 14 - 18 * static_cast<double>(series.size() - 1 - i);
    const double lx = kLeft + pw - 250;
    if (i == 0) {
      svg += "<rect x=\"" + SvgNum(lx - 8) + "\" y=\"" + SvgNum(ly - 12) + "\" width=\"250\" height=\"" +
             SvgNum(18 * static_cast<double>(series.size()) + 6) + "\" fill=\"white\" fill-opacity=\"0.85\"/>\n";
    }
    svg += "<line x1=\"" + SvgNum(lx) + "\" y1=\"" + SvgNum(ly) + "\" x2=\"" + SvgNum(lx + 24) + "\" y2=\"" + SvgNum(ly) +
           "\" stroke=\"" + colour + "\" stroke-width=\"2\"/>\n";
    svg += "<text x=\"" + SvgNum(lx + 30) + "\" y=\"" + SvgNum(ly + 4) + "\">" + SvgEscape(series[i].name) +
           " (mean, 10-90 %)</text>\n";
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace flotilla::monitor
