// An SVG plot of yield against step: one curve (the mean) per ruleset with a
// band from the 10 % to the 90 % quantile, as the paper's Figure 3 (a, d).
#pragma once

#include <string>
#include <vector>

#include "world/yield_stats.h"

namespace flotilla::monitor {

struct YieldSeries {
  std::string name;
  std::vector<world::YieldPoint> curve;
};

// `max_yield` sets the vertical axis; `x_label` names the horizontal one.
std::string YieldPlotSvg(const std::string& title, const std::vector<YieldSeries>& series, int max_yield,
                         const std::string& x_label = "steps (encounters)");

}  // namespace flotilla::monitor
