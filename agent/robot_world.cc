#include "agent/robot_host_core.h"

namespace flotilla::agent::host {

void Host::WorldBack() {
  spdlog::warn("the world is back after {:.1f} s: the latches it released are let go", ToS(WallNs() - world_lost_at_));
  world_lost_at_ = 0;
  for (int r = 0; r < count_; ++r) {
    for (size_t slot = 1; slot < robots_[r].ports.size(); ++slot) {
      Port& p = robots_[r].ports[slot];
      if (p.contact == 0) continue;
      p.contact = 0;
      ++stats_.releases;
      Handle(r, [&](Controller& c, Effects& out) { c.OnReleased(static_cast<int>(slot), out); });
    }
  }
}

void Host::TakeRoster() {
  bus::TakeLoaned<flotilla_dds_Roster>(roster_r_.get(), [&](const flotilla_dds_Roster& s,
                                                            const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    if (s.run_id != c_.run_id || !FromWorld(roster_s_.Of(info.publication_handle))) {
      rejected_.Count("roster", "not from this run's world");
      return;
    }
    if (const char* why = RosterProblem(hosts_, s)) {
      rejected_.Count("roster", why);
      return;
    }
    for (uint32_t k = 0; k < s.participants._length / 16; ++k) {
      dds_guid_t g{};
      std::memcpy(g.v, s.participants._buffer + 16 * k, sizeof g.v);
      const int host = static_cast<int>(s.first_host + k);
      // A process started again (swarm.restart "fresh") numbers its link
      // messages from 1 again.
      if (auto it = roster_.find(host); it != roster_.end() && !bus::SameParticipant(it->second, g)) {
        seq_in_.erase(host);
      }
      roster_[host] = g;
    }
  });
}

void Host::TakeLatchStates() {
  bus::TakeAll<flotilla_dds_LatchState>(latch_r_.get(),
                                        [&](const flotilla_dds_LatchState& s, const dds_sample_info_t& info) {
                                          if (info.valid_data && LatchHolds(s, info)) OnLatchState(s);
                                        });
}

bool Host::FromWorld(const bus::Sender* from) {
  if (!from || from->id.role != bus::Role::kWorld || from->id.run_id != c_.run_id) return false;
  if (!world_pp_) world_pp_ = from->participant;
  return bus::SameParticipant(*world_pp_, from->participant);
}

bool Host::ClockHolds(const flotilla_dds_Clock& s, const dds_sample_info_t& info) {
  if (s.run_id != c_.run_id || !FromWorld(clock_s_.Of(info.publication_handle))) {
    rejected_.Count("clock", "not from this run's world");
    return false;
  }
  if (const char* why = ClockProblem(s)) {
    rejected_.Count("clock", why);
    return false;
  }
  return true;
}

bool Host::LatchHolds(const flotilla_dds_LatchState& s, const dds_sample_info_t& info) {
  if (!FromWorld(latch_s_.Of(info.publication_handle))) {
    rejected_.Count("latch state", "not from the world");
    return false;
  }
  if (ForNeighbour(s.robot)) return false;  // for a process that shares the partition
  if (const char* why = LatchStateProblem(limits_, here_, s)) {
    rejected_.Count("latch state", why);
    return false;
  }
  return true;
}

void Host::OnLatchState(const flotilla_dds_LatchState& s) {
  const int r = static_cast<int>(s.robot) - first_;
  if (r < 0 || r >= count_ || s.slot < 1 || s.slot >= robots_[r].ports.size()) return;
  Port& p = robots_[r].ports[s.slot];
  spdlog::trace("robot {}:{} latch state {} contact {} with {}:{} (port: contact {})", s.robot, s.slot, s.state,
                s.contact, s.peer, s.peer_slot, p.contact);
  p.seen = std::max(p.seen, s.contact);
  if (s.state == 1) {
    if (p.contact != 0) Handle(r, [&](Controller& c, Effects& out) { c.OnReleased(s.slot, out); });
    p.contact = s.contact;
    p.peer = s.peer;
    p.peer_slot = s.peer_slot;
    p.dir = LinkDirection();
    ++stats_.contacts;
    Handle(r, [&](Controller& c, Effects& out) { c.OnContact(s.slot, s.peer, s.peer_slot, out); });
    // Messages that outran the world's notice of this contact.
    for (size_t i = 0; i < early_.size();) {
      Delivery& d = early_[i];
      if (d.robot == r && d.slot == s.slot && d.contact <= p.seen) {
        if (d.contact == p.contact) {
          deliveries_.push(d);
        } else {
          ++stats_.messages_dropped;
        }
        early_[i] = early_.back();
        early_.pop_back();
      } else {
        ++i;
      }
    }
  } else if (s.state == 3 && p.contact == s.contact) {
    p.contact = 0;
    ++stats_.releases;
    Handle(r, [&](Controller& c, Effects& out) { c.OnReleased(s.slot, out); });
  }
}

}  // namespace flotilla::agent::host
