// `flotilla flow`: the tank's flow field. `show` writes a scenario's (or a
// CSV's) field as CSV and as an SVG quiver plot; `from-trajectory` derives a
// field from a tracked floating globe (paper Eq. 2); `track` simulates such
// a globe in a field (a reference where no tank is at hand); `calibrate`
// compares the step lengths and angles of modules simulated in a field with
// a reference track (Kolmogorov-Smirnov distance, the paper's target < 0.2).
#pragma once

#include <CLI/CLI.hpp>

#include <ostream>
#include <string>

namespace flotilla::deploy {

struct FlowArgs {
  std::string scenario_path;   // its `tank` gives the model and the flow
  std::string field_path;      // a CSV field instead
  std::string track_path;      // from-trajectory, calibrate: the reference
  std::string out_path, svg_path;
  int cells = 50;
  double radius_m = 0;         // from-trajectory: 0 = the scenario's tank (0.6 m by default)
  double duration_s = 600, sample_s = 0.1, noise_n = 0.005;
  int tracks = 3;
  uint64_t seed = 1;
  double max_ks = 0.2;
  std::string body = "lily";   // calibrate: lily or globe
  CLI::App *show = nullptr, *from = nullptr, *track = nullptr, *calibrate = nullptr;
};

CLI::App* AddFlowCommand(CLI::App& app, FlowArgs& args);
int RunFlow(const FlowArgs& args, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
