// The sweeps' SVG line plot: every axis number drawn once, step curves
// without markers.
#include "monitor/line_plot.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

namespace flotilla::monitor {
namespace {

// The texts of the labels anchored `anchor` ("end": y ticks; "middle": x
// ticks and axis titles). (No std::regex: GCC 12's libstdc++ regex trips
// -Wmaybe-uninitialized in the sanitizer build.)
std::vector<std::string> Labels(const std::string& svg, const std::string& anchor) {
  const std::string open = "text-anchor=\"" + anchor + "\">";
  std::vector<std::string> out;
  for (size_t at = svg.find(open); at != std::string::npos; at = svg.find(open, at)) {
    at += open.size();
    out.push_back(svg.substr(at, svg.find("</text>", at) - at));
  }
  return out;
}

TEST(LinePlotTest, EachTickIsDrawnOnce) {
  // Up to 3,000 on y (four steps of 1,000) and six values on x.
  Panel p{"time (s)", {{"rgs", {{0, 100}, {0.5, 900}, {1, 3000}}}}};
  const std::string svg = LinePlotSvg("a sweep", "link.delay", {p});
  const std::vector<std::string> y = Labels(svg, "end");
  EXPECT_EQ(std::set<std::string>(y.begin(), y.end()).size(), y.size()) << svg;
  EXPECT_EQ(y, (std::vector<std::string>{"0", "1000", "2000", "3000", "4000"}));
  std::vector<std::string> x = Labels(svg, "middle");
  // The axis labels are centred too.
  x.erase(std::remove_if(x.begin(), x.end(), [](const std::string& s) { return s == "link.delay" || s == "time (s)"; }),
          x.end());
  EXPECT_EQ(x, (std::vector<std::string>{"0", "0.2", "0.4", "0.6", "0.8", "1"}));
}

TEST(LinePlotTest, AStepCurveHasNoMarkers) {
  Panel p{"fraction", {{"runs", {{0, 0}, {10, 0}, {10, 0.5}, {20, 0.5}, {20, 1}}, false}}};
  const std::string svg = LinePlotSvg("runs", "simulated time (s)", {p});
  EXPECT_EQ(svg.find("<circle"), std::string::npos);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
}

}  // namespace
}  // namespace flotilla::monitor
