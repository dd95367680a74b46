// The plan of a process swarm (idl/flotilla.proto RunPlan): a scenario
// resolved by `flotilla run` and written into the run folder; flotilla-world
// and every flotilla-agent read it, so that they agree on the ruleset, the
// link, the clock and the seed.
#pragma once

#include <string>

#include "agent/controller.h"
#include "agent/intervention.h"
#include "agent/link_model.h"
#include "deploy/io/ruleset_io.h"
#include "deploy/io/scenario_io.h"
#include "deploy/io/textproto.h"
#include "flotilla.pb.h"

namespace flotilla::deploy {

inline constexpr uint32_t kMaxSwarmRobots = 1'000'000;  // what a plan may ask for (ids fit 24 bits)

// A fresh run id: random and never 0 (0 means "no run" on the bus). Two
// launchers started in one second must not draw one id, or each would take
// the other's processes for its own; a clock-and-pid id did (pids n and n+1).
uint32_t NewRunId();

pb::RunPlan MakeRunPlan(const SimSetup& setup, uint32_t run_id, uint32_t domain, const std::string& run_dir);

// A loaded plan, checked, with the values the processes use.
struct LoadedPlan {
  pb::RunPlan proto;
  RulesetFile ruleset;  // with the target
  agent::ControllerOptions controller;
  agent::LinkOptions link;
  std::vector<agent::Intervention> interventions;  // the schedule, in time order
  int hosts() const {
    const int k = static_cast<int>(proto.robots_per_process());
    return (static_cast<int>(proto.modules()) + k - 1) / k;
  }
};

StatusOr<LoadedPlan> LoadRunPlan(const std::string& path);
// A binary RunPlan (the run's description on the bus); `where` names it in errors.
StatusOr<LoadedPlan> ParseRunPlan(const std::string& bytes, const std::string& where);
// Checks a plan; `map` locates its fields in errors.
StatusOr<LoadedPlan> CheckRunPlan(const pb::RunPlan& proto, const SourceMap& map);

// A live intervention as a person asks for it (written form: the delay as
// text, what it leaves out the run's link), resolved on the run's swarm and
// link into the bytes a run control carries; `where` names it in errors.
StatusOr<std::string> LiveInterventionBytes(const LoadedPlan& plan, const pb::Intervention& written,
                                            const std::string& where);

}  // namespace flotilla::deploy
