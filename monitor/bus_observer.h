// The monitor's DDS adapter: joins a run's domain as an observer and turns
// what it hears into the tracker's plain observations. It reads robot
// status, rule events, poses, the world's status and the run's description;
// it writes only run controls (pause, resume, a new factor, stop), and
// nothing a robot reads. Its readers never hold a writer back (best effort
// where the writers keep everything: bus::Participant::ObserverReader), so a
// stalled, killed or restarted monitor changes nothing in the run. It does
// not read the clock: the world counts the clock's readers to know that
// every robot is there.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "monitor/tracker.h"
#include "synth/status.h"

namespace flotilla::monitor {

struct PoseObs {
  int first = 0;  // robots first .. first + x.size() - 1
  std::vector<double> x, y, yaw;
  double t = 0;
  int64_t world_wall_ns = 0;  // the world's CLOCK_MONOTONIC at the write
};

struct RunInfoObs {
  uint32_t run_id = 0;
  std::string plan;  // a serialized RunPlan
};

// Everything taken in one poll, in arrival order per kind.
struct BusBatch {
  std::vector<RobotObs> statuses;
  std::vector<int> lost;  // robots whose status writer lost its liveliness
  std::vector<RuleObs> events;
  std::vector<PoseObs> poses;
  std::optional<WorldObs> world;  // the newest
  std::optional<RunInfoObs> info;
  uint64_t rejected = 0;  // samples that failed validation (dropped)
  bool empty() const {
    return statuses.empty() && lost.empty() && events.empty() && poses.empty() && !world && !info;
  }
  void Clear();
};

class BusObserver {
 public:
  static StatusOr<std::unique_ptr<BusObserver>> Create(uint32_t domain);
  virtual ~BusObserver() = default;
  // Waits up to `timeout_ns` for something, then takes all there is.
  virtual void Poll(int64_t timeout_ns, BusBatch& out) = 0;
  // A run control to the world of run `run_id`.
  virtual Status Send(uint32_t run_id, uint8_t command, double real_time_factor) = 0;
  // Robot status writers matched (processes heard from).
  virtual int writers_matched() const = 0;
};

}  // namespace flotilla::monitor
