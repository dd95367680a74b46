// One ruleset's ensemble under a resolved setup, at either level (the
// microscopic model, or robot controllers in a well-mixed world or the
// tank): what `flotilla sim` reports and the Python module returns, run by
// the same code so that both say the same of the same seed.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "deploy/io/scenario_io.h"
#include "synth/status.h"
#include "world/agent_trace.h"
#include "world/agent_world.h"
#include "world/ensemble.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {

// One completed run of the agent level.
struct AgentRun {
  uint32_t index = 0;  // drew from the random stream (seed, index)
  world::AgentRunResult result;
};

struct SimEnsemble {
  std::string name;                  // the ruleset's
  bool agents = false;
  world::Ensemble ensemble;          // the completed runs, in run order
  world::EnsembleSummary summary;
  double seconds = 0;                // wall time
  // Agent level only.
  std::vector<AgentRun> agent_runs;  // beside ensemble.runs, one for one
  world::Distribution max_yield_time_s, first_target_time_s;
  std::vector<double> sample_time_s;  // mean simulated time at each sample
  world::AgentFaults faults;          // summed over the runs
};

struct SimEnsembleOptions {
  const std::atomic<bool>* stop = nullptr;  // set: the runs end early (ensemble.interrupted)
  world::Progress progress;                 // (runs done, total), from the calling thread
  bool keep_history = false;                // agent level: every run's rule applications
  world::AgentTrace* trace = nullptr;       // agent level: shown run 0 as it happens
};

// Fails if a run found the ruleset misbehaving (prefixed with its name).
StatusOr<SimEnsemble> RunSimEnsemble(const SimSetup& s, const NamedRuleset& r, const SimEnsembleOptions& o);

}  // namespace flotilla::deploy
