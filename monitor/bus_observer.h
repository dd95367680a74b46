// The monitor's DDS adapter: joins a run's domain as an observer and turns
// every sample it takes into its Protobuf mirror (idl/flotilla.proto,
// "recordings"), checked first (ids in range, poses finite; the rejected
// are counted). It reads robot status, rule events, poses, the world's
// status and clock, latch states (every process's partition) and, when
// asked, link messages; it writes only run controls (pause, resume, a new
// factor, stop), nothing a robot reads. Its readers never hold a writer
// back (best effort where the writers keep everything:
// bus::Participant::ObserverReader), so a stalled, killed or restarted
// observer changes nothing in the run; the world counts only robots'
// processes among the readers it waits for.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "idl/bus.h"
#include "monitor/bus_batch.h"
#include "synth/status.h"

namespace flotilla::monitor {

struct BusObserverOptions {
  bool latches = true;  // latch states (every process's partition)
  bool links = false;   // link messages (every process's partition; many)
  // A recording: rule events read reliably (bus::Participant::RecorderReader),
  // so that the recording holds every one the world heard.
  bool complete_events = false;
  uint32_t run_id = 0;  // the run, if known (the participant says so: idl/sender.h)
  // Run controls are signed with the run's key (idl/control_auth.h); a
  // monitor without it can watch but not control the run.
  std::optional<std::array<uint8_t, 32>> control_key;
  // A monitor started with the run: once it hears every one of these
  // processes' status and rule event writers (and the world's), it tells
  // the world (bus::kObserverReady), which waits for it before the clock.
  int announce_ready_hosts = 0;
  int robots_per_process = 0;  // the run's, if known: a robot's process before the roster is heard
  // A secure run's monitor credentials (deploy/launch/run_security.h).
  std::optional<bus::SecurityFiles> security;
};

class BusObserver {
 public:
  static StatusOr<std::unique_ptr<BusObserver>> Create(uint32_t domain, BusObserverOptions options = {});
  virtual ~BusObserver() = default;
  // Waits up to `timeout_ns` for something, then takes all there is.
  virtual void Poll(int64_t timeout_ns, BusBatch& out) = 0;
  // A run control to the world of run `run_id` (FailedPrecondition without
  // the run's control key).
  // A signed run control; `intervention`: kIntervene's bytes.
  virtual Status Send(uint32_t run_id, uint8_t command, double real_time_factor,
                      const std::string& intervention = {}) = 0;
  // Robot status writers matched (robots' processes heard from).
  virtual int writers_matched() const = 0;
};

}  // namespace flotilla::monitor
