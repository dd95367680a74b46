// A run's history read from its recording (monitor/recording_history.h),
// with the ruleset its plan names: what `flotilla check` and the Python
// module read when a run folder holds a recording rather than history.pb.
#pragma once

#include <string>

#include "deploy/io/history_io.h"
#include "deploy/io/run_plan.h"
#include "monitor/mcap_reader.h"
#include "monitor/recording_history.h"

namespace flotilla::deploy {

// Whether `path` starts with MCAP's magic (a recording, not a history file).
bool IsRecording(const std::string& path);

// A recorded live intervention read as the run's world read it.
monitor::LiveReader LiveInterventionReader(const LoadedPlan& plan);

// The recording's one run (run 0); `path` names it in errors.
StatusOr<LoadedHistory> LoadRecordingHistory(const monitor::McapReader& r, const std::string& path);

}  // namespace flotilla::deploy
