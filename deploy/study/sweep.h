// `--sweep KEY=V1,V2,...`: one agent-level parameter and the values a study
// runs it at, for `flotilla sim` (in process) and `flotilla run` (swarms of
// processes) alike. Keys: link.delay (a constant, seconds), link.loss,
// link.duplication, link.reordering, link.rate, encounter_rate, and
// intervention.N.at_s (the time of the schedule's intervention N).
#pragma once

#include <string>
#include <vector>

#include "deploy/io/scenario_io.h"
#include "synth/status.h"

namespace flotilla::deploy {

struct Sweep {
  std::string key;
  std::vector<double> values;
};

StatusOr<Sweep> ParseSweep(const std::string& text);
// The value set into the command line's overrides, which each value's
// setup is then resolved from (`sim` and `run` alike).
Status ApplySweep(const Sweep& sw, double v, SimOverrides& o);
// The keys, for help and errors: "link.delay, link.loss, ...".
std::string SweepKeys();

}  // namespace flotilla::deploy
