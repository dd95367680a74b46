#include "deploy/study/study_agents.h"

#include <chrono>
#include <cmath>

namespace flotilla::deploy {
namespace {

// The swarm stops on simulated time; the agent level counts steps too, so
// that only the time limit (or, with none, a bound far past any assembly
// time) ends it there.
constexpr uint64_t kUnboundedSteps = 10'000'000;

world::AgentOptions AsTheSwarmStops(const SimSetup& at) {
  world::AgentOptions o = at.agent;
  const int most = at.agent.modules / at.target.size();
  o.stop_at_yield = at.swarm.target_yield > 0 ? at.swarm.target_yield : most;
  o.time_limit_s = at.swarm.time_limit_s;
  if (o.world == world::WorldKind::kWellMixed || at.swarm.time_limit_s > 0) o.steps = kUnboundedSteps;
  if (o.world == world::WorldKind::kTank && at.swarm.time_limit_s > 0) {
    o.steps = static_cast<uint64_t>(std::ceil(at.swarm.time_limit_s / o.tank.model.step_s));
  }
  o.record_history = false;
  o.trace = nullptr;
  return o;
}

}  // namespace

std::vector<RunFigures> AgentLevelFigures(const SimSetup& at, int runs, const std::atomic<bool>* stop) {
  const world::AgentOptions o = AsTheSwarmStops(at);
  const synth::Ruleset& rules = at.rulesets.front().ruleset;
  std::vector<RunFigures> out;
  for (int j = 0; j < runs; ++j) {
    if (stop && stop->load()) break;
    const auto start = std::chrono::steady_clock::now();
    const world::AgentRunResult x = world::RunAgents(rules, at.target, o, at.ensemble.seed + static_cast<uint64_t>(j), 0, stop);
    if (x.run.interrupted) break;
    RunFigures f;
    f.final_yield = x.run.final_yield;
    f.reached = o.stop_at_yield > 0 && x.run.final_yield >= o.stop_at_yield;
    f.exit_code = f.reached ? 0 : 1;
    f.target_yield_time_s = f.reached ? x.end_time_s : -1;
    f.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    f.wrong = static_cast<double>(x.faults.wrong_structures);
    f.aborted = static_cast<double>(x.faults.aborted);
    f.timeout_releases = static_cast<double>(x.faults.timeout_releases);
    f.stale = static_cast<double>(x.faults.stale_firings);
    f.bonds_lost = static_cast<double>(x.faults.bonds_lost);
    f.row = {{"seed", at.ensemble.seed + static_cast<uint64_t>(j)},
             {"reached", f.reached},
             {"final_yield", f.final_yield},
             {"target_yield_time_s", f.target_yield_time_s},
             {"wall_s", f.wall_s},
             {"faults",
              {{"wrong_structures", x.faults.wrong_structures},
               {"timeout_releases", x.faults.timeout_releases},
               {"stale_firings", x.faults.stale_firings},
               {"bonds_lost", x.faults.bonds_lost},
               {"label_resets", x.faults.label_resets}}},
             {"aborted", f.aborted}};
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace flotilla::deploy
