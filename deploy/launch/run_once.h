// One `flotilla run` as a launch in named stages (deploy/launch/launch.h):
// prepare (the programs, the hosts, this host's limits, the run folder, the
// domain and plan, the DDS configurations), start (the monitor, the world,
// the agents in waves, every remote host's supervisor), watch (progress,
// early deaths, lost sessions, the wall limit, Ctrl-C), stop (the agents on
// every host, then the monitor), and the summary. A study runs it once a run.
#pragma once

#include <ostream>

#include "deploy/io/scenario_io.h"
#include "deploy/launch/run_args.h"

namespace flotilla::deploy {

// The scenario with the command line's overrides, as a run resolves it
// (over several hosts, with hub discovery).
StatusOr<SimSetup> LoadRunSetup(const RunArgs& args);

// One run's outcome: its exit code, and whether Ctrl-C (or SIGTERM) came,
// while it ran or while its dashboard was held open after it (which leaves
// the code as the run made it).
struct RunOutcome {
  int code = 0;
  bool interrupted = false;
};
// One run of `setup` (loaded by LoadRunSetup from `args`); says nothing of
// the setup's warnings (the command says them once).
RunOutcome RunOnce(const RunArgs& args, const SimSetup& setup, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
