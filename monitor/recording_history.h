// A run's history (world/history.h: every rule application with both
// halves, label resets, bonds lost) rebuilt from its recording, as the
// world would have written it: so a run whose world died still has one,
// and `flotilla check` reads recordings as well as history files.
#pragma once

#include <string>

#include "flotilla.pb.h"
#include "monitor/mcap_reader.h"
#include "synth/ruleset.h"
#include "synth/target.h"
#include "world/history.h"

namespace flotilla::monitor {

// The run's plan, from the recording's first channel (/flotilla/run).
StatusOr<pb::RunPlan> PlanOfRecording(const McapReader& r);
StatusOr<world::History> HistoryFromRecording(const McapReader& r, const synth::Ruleset& rules,
                                              const synth::Target& target, int modules);

}  // namespace flotilla::monitor
