// What an observer takes from a run in one go, as the Protobuf mirrors of
// the DDS samples (idl/flotilla.proto, "recordings"): the bus observer
// fills it; the tracker (through monitor/observations.h) and the recorder
// read it, and a replay fills it from a recording. No DDS here.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flotilla.pb.h"

namespace flotilla::monitor {

struct RunInfoObs {
  uint32_t run_id = 0;
  std::string plan;  // a serialized RunPlan
};

// Everything taken in one poll, in arrival order per kind.
struct BusBatch {
  int64_t wall_ns = 0;       // the monitor's CLOCK_MONOTONIC when taken
  int64_t unix_ns = 0;       // and the system clock (recordings' publish time)
  std::vector<pb::RobotStatus> statuses;  // a robot whose process died: robot_id and lost
  std::vector<pb::RuleEvent> events;
  std::vector<pb::PoseBlock> poses;
  std::vector<pb::WorldStatus> worlds;
  std::vector<pb::Clock> clocks;
  std::vector<pb::LatchState> latches;
  std::vector<pb::LinkMessage> links;
  std::vector<pb::AppliedIntervention> interventions;  // as the world carried them out
  std::optional<RunInfoObs> info;
  uint64_t rejected = 0;     // samples that failed validation (dropped)
  // A replay: when each rule event was heard in the recorded run (the
  // system clock), for wall latencies; empty: the batch's own time.
  std::vector<int64_t> event_unix_ns;
  // A replay that seeks: start the tracker over from the batch (its
  // statuses are a snapshot), then restore its counts from `restore`.
  bool reset = false;
  std::optional<pb::TrackerState> restore;
  void Clear();
};

}  // namespace flotilla::monitor
