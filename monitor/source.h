// Where the monitor's samples come from: the bus of a live run
// (BusObserver), or a recording played back (Replay). A source fills
// batches, takes the dashboard's controls, and says how it stands.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "monitor/bus_batch.h"

namespace flotilla::monitor {

// A replay's timeline, for the dashboard.
struct TimelineState {
  double start_s = 0, end_s = 0, position_s = 0;  // simulated
  bool playing = false;
  double speed = 1;  // simulated seconds per wall second
  std::string note;  // what the last step or jump found ("no fault after 12.0 s"), until the next command
};

class Source {
 public:
  virtual ~Source() = default;
  // Waits up to `timeout_ns` for something, then fills `out`.
  virtual void Poll(int64_t timeout_ns, BusBatch& out) = 0;
  // A control from a dashboard client (JSON with "op"): for a live run a
  // run control for the world of `run_id`; for a replay, its timeline.
  virtual void Command(const nlohmann::json& c, uint32_t run_id) = 0;
  // A live intervention's bytes for the world (a live run only); why not, if not sent.
  virtual Status Intervene(const std::string& intervention, uint32_t run_id) {
    (void)intervention;
    (void)run_id;
    return Status::FailedPrecondition("a replay takes no intervention");
  }
  virtual int writers_matched() const { return 0; }
  virtual std::optional<TimelineState> timeline() const { return std::nullopt; }
};

}  // namespace flotilla::monitor
