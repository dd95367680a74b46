// A small SVG line plot with one or more panels side by side, each with its
// own y axis: for sweeps (a quantity against a parameter).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace flotilla::monitor {

struct Panel {
  std::string y_label;
  struct Series {
    std::string name;
    std::vector<std::pair<double, double>> points;  // (x, y)
    bool markers = true;  // a dot at every point (off for a step curve)
  };
  std::vector<Series> series;
};

std::string LinePlotSvg(const std::string& title, const std::string& x_label, const std::vector<Panel>& panels);

}  // namespace flotilla::monitor
