// What the monitor knows of a run before any sample: its ruleset and
// target, how many robots, which world, and for the tank its size and flow
// field. Built from the run's plan by the caller (deploy/ reads plans; the
// monitor knows no file format), from the run folder or from the run's
// description on the bus.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "synth/ruleset.h"
#include "synth/target.h"

namespace flotilla::monitor {

struct FlowGrid {
  int nx = 0, ny = 0;         // cells
  double x0 = 0, y0 = 0;      // the centre of cell (0, 0), metres
  double cell_m = 0;
  std::vector<float> u, v;    // m/s, row-major (y outer)
};

struct RunDescription {
  uint32_t run_id = 0;
  uint32_t domain_id = 0;
  std::string name;
  std::string run_dir;        // empty if unknown (joined from the bus)
  int modules = 0;
  int robots_per_process = 1;
  synth::Ruleset ruleset;
  synth::Target target;
  bool spatial = false;       // the tank: robots have poses
  int interventions = 0;      // the plan's schedule (docs/interventions.md)
  double tank_radius_m = 0;
  double module_side_m = 0;
  FlowGrid flow;              // empty for the well-mixed world
  double real_time_factor = 0;  // as planned
  std::string plan;             // the plan itself (a serialized RunPlan), for recordings
};

}  // namespace flotilla::monitor
