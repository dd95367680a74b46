// A run's history (world/history.h: every rule application with both
// halves, label resets, bonds lost) rebuilt from its recording, as the
// world would have written it: so a run whose world died still has one,
// and `flotilla check` reads recordings as well as history files.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "agent/intervention.h"
#include "flotilla.pb.h"
#include "monitor/mcap_reader.h"
#include "synth/ruleset.h"
#include "synth/target.h"
#include "world/history.h"

namespace flotilla::monitor {

// The run's plan, from the recording's first channel (/flotilla/run).
StatusOr<pb::RunPlan> PlanOfRecording(const McapReader& r);
// `schedule` is the plan's (resolved, in its order): the recording's
// interventions (/flotilla/intervention) name theirs by its place there;
// a live one (numbered after them) is read by `live` (none: left out).
using LiveReader = std::function<StatusOr<agent::Intervention>(const pb::Intervention&)>;
StatusOr<world::History> HistoryFromRecording(const McapReader& r, const synth::Ruleset& rules,
                                              const synth::Target& target, int modules,
                                              const std::vector<agent::Intervention>& schedule = {},
                                              const LiveReader& live = {});

}  // namespace flotilla::monitor
