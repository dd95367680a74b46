// Robots' leavings held a moment before they are told as losses.
//
// Robots leave when the world ends the run, and the world's end and a
// robot's leaving come from different writers, with no order between them:
// on a busy machine a leaving can reach the monitor first, and told at once
// it would be a robot lost mid-run, not the run's end. A leaving heard while
// the run goes on is therefore held for a grace of wall time; released when
// the grace is over it is a loss, released after the end was heard it is
// the robot's end. A robot heard again before its grace is over (a process
// started again) had really left: its leaving is released before the news.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "flotilla.pb.h"

namespace flotilla::monitor {

class LossHold {
 public:
  // One second: far more than the two writers' delays differ by under load,
  // and short enough that a real loss is on the page while it matters.
  static constexpr int64_t kGraceNs = 1'000'000'000;

  explicit LossHold(int64_t grace_ns = kGraceNs) : grace_ns_(grace_ns) {}

  // Takes the leavings out of `statuses` (heard at `wall_ns`, when the
  // latest simulated time heard was `sim_ns`, their time), and puts back,
  // just before a robot's news, the leaving it held for that robot.
  void Take(std::vector<pb::RobotStatus>& statuses, int64_t wall_ns, int64_t sim_ns);

  // The leavings whose grace is over at `wall_ns`, or all of them with
  // `all`, in the order heard.
  std::vector<pb::RobotStatus> Release(int64_t wall_ns, bool all);

  // When the next grace is over; the largest time when none is held.
  int64_t next_due_ns() const;
  bool empty() const { return held_.empty(); }
  void Clear() { held_.clear(); }

 private:
  struct Held {
    pb::RobotStatus status;
    int64_t due_ns;
  };
  int64_t grace_ns_;
  std::vector<Held> held_;  // in the order heard: few, rarely more than a swarm's
};

}  // namespace flotilla::monitor
