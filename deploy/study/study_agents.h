// `flotilla run --compare-agents`: the in-process agent level (world/
// agent_world.h) run on the setup of a study value, for the figures beside
// the process swarm's. Run J is seeded as the study's run J (seed + J), and
// it stops as the swarm does: at the swarm's target yield (the maximum
// unless given) or its simulated time limit.
#pragma once

#include <atomic>
#include <vector>

#include "deploy/io/scenario_io.h"
#include "deploy/study/study_figures.h"

namespace flotilla::deploy {

std::vector<RunFigures> AgentLevelFigures(const SimSetup& at, int runs, const std::atomic<bool>* stop);

}  // namespace flotilla::deploy
