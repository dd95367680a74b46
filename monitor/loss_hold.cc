#include "monitor/loss_hold.h"

#include <algorithm>

namespace flotilla::monitor {

void LossHold::Take(std::vector<pb::RobotStatus>& statuses, int64_t wall_ns, int64_t sim_ns) {
  if (held_.empty() && std::none_of(statuses.begin(), statuses.end(), [](const pb::RobotStatus& s) { return s.lost(); })) {
    return;  // the common case: nothing to hold, nothing held
  }
  std::vector<pb::RobotStatus> out;
  out.reserve(statuses.size());
  auto held_of = [&](uint32_t robot) {
    return std::find_if(held_.begin(), held_.end(), [&](const Held& h) { return h.status.robot_id() == robot; });
  };
  for (pb::RobotStatus& s : statuses) {
    auto h = held_of(s.robot_id());
    if (s.lost()) {
      if (h != held_.end()) continue;  // its leaving is held already
      s.set_sim_time_ns(sim_ns);
      held_.push_back({std::move(s), wall_ns + grace_ns_});
      continue;
    }
    if (h != held_.end()) {
      out.push_back(std::move(h->status));
      held_.erase(h);
    }
    out.push_back(std::move(s));
  }
  statuses = std::move(out);
}

std::vector<pb::RobotStatus> LossHold::Release(int64_t wall_ns, bool all) {
  std::vector<pb::RobotStatus> out;
  auto due = [&](const Held& h) { return all || h.due_ns <= wall_ns; };
  for (Held& h : held_) {
    if (due(h)) out.push_back(std::move(h.status));
  }
  std::erase_if(held_, due);
  return out;
}

int64_t LossHold::next_due_ns() const {
  int64_t next = std::numeric_limits<int64_t>::max();
  for (const Held& h : held_) next = std::min(next, h.due_ns);
  return next;
}

}  // namespace flotilla::monitor
