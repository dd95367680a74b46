// When agent processes that died mid-run are started again (swarm.restart
// "fresh"), by the launcher for its own and by `flotilla host` for a remote
// host's: once the robots' lease has surely run out (the world takes a new
// process for a slot only when all its robots are given up, and reads each
// status once), and at most a few times each, so that a process that cannot
// live is not started for ever.
#pragma once

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace flotilla::deploy {

class RestartSchedule {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr int kMaxRestarts = 3;

  RestartSchedule() = default;
  RestartSchedule(bool enabled, double lease_s) : enabled_(enabled), wait_(std::chrono::duration<double>(lease_s + 1)) {}

  // Agent `name` ended early at `now`: true if it will be started again.
  bool Ended(const std::string& name, Clock::time_point now) {
    if (!enabled_ || count_[name] >= kMaxRestarts) return false;
    ++count_[name];
    due_[name] = now + std::chrono::duration_cast<Clock::duration>(wait_);
    return true;
  }
  // The agents due at `now`, taken off the schedule.
  std::vector<std::string> Due(Clock::time_point now) {
    std::vector<std::string> out;
    for (auto it = due_.begin(); it != due_.end();) {
      if (it->second <= now) {
        out.push_back(it->first);
        it = due_.erase(it);
      } else {
        ++it;
      }
    }
    return out;
  }
  bool pending() const { return !due_.empty(); }
  int total() const {
    int n = 0;
    for (const auto& [name, c] : count_) n += c;
    return n;
  }
  double wait_s() const { return wait_.count(); }

 private:
  bool enabled_ = false;
  std::chrono::duration<double> wait_{0};
  std::map<std::string, int> count_;
  std::map<std::string, Clock::time_point> due_;
};

}  // namespace flotilla::deploy
