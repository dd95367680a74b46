#include "world/world_host_core.h"

namespace flotilla::world::host {

bool Host::Discovered() {
  if (discovered_ < c_.modules) return false;
  // The run's recording monitors, for a bounded time (a monitor that died
  // does not hold the run back).
  if (static_cast<int>(ready_observers_.size()) < c_.observers) {
    const int64_t wall = bus::MonotonicNs();
    if (robots_seen_at_ == 0) robots_seen_at_ = wall;
    if (ToS(wall - robots_seen_at_) < c_.observer_wait_s) return false;
    if (!observers_warned_) {
      spdlog::warn("{} of {} monitors of the run are ready after {:.0f} s: the clock starts without them",
                   ready_observers_.size(), c_.observers, c_.observer_wait_s);
      observers_warned_ = true;
    }
  }
  // Each process's own readers, all of a partition's (observers read every
  // partition, and may have matched first).
  for (int m = 0; m < bus::Mailboxes(hosts_, c_.mailbox_group); ++m) {
    const int first = m * c_.mailbox_group, members = std::min(c_.mailbox_group, hosts_ - first);
    const std::string part = bus::HostPartition(first, c_.mailbox_group);
    if (bus::MatchedReadersNaming(latch_w_[m].get(), part) < members ||
        bus::MatchedReadersNaming(relay_w_[m].get(), part) < members) {
      return false;
    }
  }
  for (const bus::Entity* r : {&request_r_, &event_r_, &relay_r_}) {
    dds_subscription_matched_status_t m{};
    dds_get_subscription_matched_status(r->get(), &m);
    // Rule events: the world's own writer (of bond losses) is one of them.
    const int own = r == &event_r_ ? 1 : 0;
    if (static_cast<int>(m.current_count) < hosts_ + own) return false;
  }
  if (c_.virtual_time) {
    dds_subscription_matched_status_t m{};
    dds_get_subscription_matched_status(report_r_.get(), &m);
    if (static_cast<int>(m.current_count) < hosts_) return false;
    int granted = 0;
    for (const bus::Entity& w : grant_w_) granted += bus::MatchedReadersOfWritersTo(w.get(), status_r_.get());
    if (granted < hosts_) return false;
  }
  // Clock readers of robots' processes (those that write robot status),
  // not of observers.
  return bus::MatchedReadersOfWritersTo(clock_w_.get(), status_r_.get()) >= hosts_;
}

std::string Host::DiscoveryProgress() const {
  int latch = 0, relay = 0;
  for (size_t m = 0; m < latch_w_.size(); ++m) {
    const std::string part = bus::HostPartition(static_cast<int>(m) * c_.mailbox_group, c_.mailbox_group);
    latch += bus::MatchedReadersNaming(latch_w_[m].get(), part);
    relay += bus::MatchedReadersNaming(relay_w_[m].get(), part);
  }
  auto writers = [](const bus::Entity& r) {
    dds_subscription_matched_status_t m{};
    dds_get_subscription_matched_status(r.get(), &m);
    return static_cast<int>(m.current_count);
  };
  return fmt::format("robots seen {}/{}; processes matched: latch states {}/{}, relay {}/{}, requests {}, "
                     "events {}, relayed links {}, clock {}",
                     discovered_, c_.modules, latch, hosts_, relay, hosts_, writers(request_r_), writers(event_r_),
                     writers(relay_r_), bus::MatchedReaders(clock_w_.get()));
}

bool Host::FromRobotsHost(bus::Senders& senders, const dds_sample_info_t& info, uint32_t robot, const char* topic) {
  if (!ValidRobot(robot)) {
    rejected_.Count(topic, "robot out of range");
    return false;
  }
  const bus::Sender* from = senders.Of(info.publication_handle);
  const std::optional<dds_guid_t>& bound = host_pp_[HostOf(robot)];
  if (!from || !bound || !bus::SameParticipant(from->participant, *bound)) {
    rejected_.Count(topic, "not from the process that hosts the robot");
    return false;
  }
  return true;
}

bool Host::BindStatus(const flotilla_dds_RobotStatus& s, const dds_sample_info_t& info) {
  const bus::Sender* from = status_s_.Of(info.publication_handle);
  if (!from) {
    rejected_.Count("robot status", "unknown writer");
    return false;
  }
  const bus::Identity& id = from->id;
  if (id.role != bus::Role::kAgent || id.run_id != c_.run_id) {
    if (id.role != bus::Role::kUnknown && id.run_id != c_.run_id && id.run_id != 0 && !running_) {
      r_.conflict = fmt::format("DDS domain {1} is in use by another run (id {0}): its {2} process publishes "
                                "robot {3}'s status; give this run another --domain",
                                id.run_id, c_.domain, bus::RoleName(id.role), s.robot_id);
    }
    rejected_.Count("robot status", id.run_id != c_.run_id ? "of another run" : "not from an agent");
    return false;
  }
  const int host = HostOf(s.robot_id);
  if (id.host != host) {
    rejected_.Count("robot status", "from a process that does not host the robot");
    return false;
  }
  std::optional<dds_guid_t>& bound = host_pp_[host];
  if (!bound && !running_) bound = from->participant;
  if (bound && running_ && c_.restart && !bus::SameParticipant(*bound, from->participant) && AllGivenUp(host)) {
    spdlog::warn("process {} started again: its robots come back fresh", host);
    {
      std::lock_guard<std::mutex> lock(host_pp_mu_);
      bound = from->participant;
    }
    ++r_.restarts;
    event_seq_[host] = agent::SeqWindow{};  // its rule events count from the start again
    // Its robots start from the initial label: so the history says.
    const int first = host * c_.robots_per_host, last = std::min(c_.modules, first + c_.robots_per_host);
    const int64_t now = Now(bus::MonotonicNs());
    for (int r = first; r < last; ++r) {
      killed_[r] = 0;
      recorder_.OnReset(ToS(now), r);
      RobotEvent(r, bus::kRestartedEvent, now);
    }
    PublishRoster();
  }
  if (!bound || !bus::SameParticipant(*bound, from->participant)) {
    if (!running_) {
      r_.conflict = fmt::format("two participants on DDS domain {} claim process {} of run {}: another run with "
                                "this run's id, or a stranger; give this run another --domain",
                                c_.domain, host, c_.run_id);
    }
    rejected_.Count("robot status", "not from the process that hosts the robot");
    return false;
  }
  if (const char* why = agent::StatusProblem(limits_, s)) {
    rejected_.Count("robot status", why);
    return false;
  }
  return true;
}

void Host::TakeRunInfo() {
  bus::TakeLoaned<flotilla_dds_RunInfo>(info_r_.get(), [&](const flotilla_dds_RunInfo& s,
                                                           const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    const bus::Sender* from = info_s_.Of(info.publication_handle);
    if (from && bus::SameParticipant(from->participant, self_)) return;
    if (s.run_id == c_.run_id && from && from->id.role == bus::Role::kWorld) {
      if (!running_) {
        r_.conflict = fmt::format("another world of run {} is on DDS domain {}: another run with this run's id; give "
                                  "this run another --domain",
                                  c_.run_id, c_.domain);
      }
      rejected_.Count("run info", "another world of this run");
      return;
    }
    if (!running_) {
      r_.conflict = fmt::format("DDS domain {1} is in use by another run (id {0}); give this run another --domain",
                                s.run_id, c_.domain);
    }
    if (!foreign_warned_) {
      spdlog::warn("another run (id {}) appeared on DDS domain {}: its samples are refused", s.run_id, c_.domain);
      foreign_warned_ = true;
    }
    rejected_.Count("run info", "of another run");
  });
}

// A robot counts its hops from its process's start: one started again
// counts from 0, and what its last process counted stays in the sums.
void Host::CountHops(int robot, const flotilla_dds_RobotStatus& s) {
  HopCount& c = hop_counts_[static_cast<size_t>(robot)];
  const bool restarted = s.hops < c.hops || s.late_hops < c.late;
  hops_ += restarted ? s.hops : s.hops - c.hops;
  late_hops_ += restarted ? s.late_hops : s.late_hops - c.late;
  c = {s.hops, s.late_hops};
}

void Host::TakeStatus() {
  bus::TakeAll<flotilla_dds_RobotStatus>(status_r_.get(), [&](const flotilla_dds_RobotStatus& s,
                                                              const dds_sample_info_t& info) {
    if (!ValidRobot(s.robot_id)) {
      rejected_.Count("robot status", "robot out of range");
      return;
    }
    const int robot = static_cast<int>(s.robot_id);
    if (info.valid_data) {
      if (!BindStatus(s, info)) return;
      OnStatus(robot, s, info);
      // Cyclone adds no sample for an instance's end while its newest
      // sample is unread: then that sample carries the end.
      if (info.instance_state == DDS_IST_ALIVE) return;
    }
    if (info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED && !DisposedByItsProcess(robot, info)) return;
    OnGone(robot);
  });
  RecheckDisposed();
}

void Host::OnStatus(int robot, const flotilla_dds_RobotStatus& s, const dds_sample_info_t& info) {
  if (!seen_[robot]) {
    seen_[robot] = 1;
    ++discovered_;
  }
  CountHops(robot, s);
  if (info.instance_state != DDS_IST_ALIVE) return;
  disposed_while_live_.erase(robot);
  if (running_ && !table_.alive(robot) && !killed_[robot]) {
    // Its lease ran out (a starved process), but it lives.
    spdlog::warn("robot {} is back", robot);
    table_.Revive(robot);
    r_.revived.push_back(robot);
  }
}

// A dispose names its writer only in a sample of its own. One that came
// with the robot's last data names the robot's writer: the robot ended if
// that writer is gone (checked again until it is, or the robot writes).
bool Host::DisposedByItsProcess(int robot, const dds_sample_info_t& info) {
  const bus::Sender* from = status_s_.Of(info.publication_handle);
  const std::optional<dds_guid_t>& bound = host_pp_[HostOf(robot)];
  if (from && (!bound || !bus::SameParticipant(from->participant, *bound))) {
    rejected_.Count("robot status", "disposed by a process that does not host the robot");
    return false;
  }
  if (!info.valid_data || !from || !bus::StillMatched(status_r_.get(), info.publication_handle)) return true;
  disposed_while_live_[robot] = info.publication_handle;
  return false;
}

void Host::RecheckDisposed() {
  for (auto it = disposed_while_live_.begin(); it != disposed_while_live_.end();) {
    if (bus::StillMatched(status_r_.get(), it->second)) {
      ++it;
      continue;
    }
    const int robot = it->first;
    it = disposed_while_live_.erase(it);
    OnGone(robot);
  }
}

// Its process died or stopped, or the robot left.
void Host::OnGone(int robot) {
  if (!seen_[robot]) return;
  // Before the clock runs a robot cannot hold a latch; one that is gone is
  // unseen again, so that the clock never starts without it: the discovery
  // waits for its return.
  if (!running_) {
    spdlog::warn("robot {} was lost before the start", robot);
    seen_[robot] = 0;
    --discovered_;
    return;
  }
  if (!table_.alive(robot)) return;
  spdlog::warn("robot {} is gone: its latches are released", robot);
  GiveUp(robot, Now(bus::MonotonicNs()));
}

void Host::GiveUp(int robot, int64_t now) {
  r_.dead.push_back(robot);
  recorder_.OnDeath(ToS(now), robot);
  RobotEvent(robot, bus::kGivenUpEvent, now);
  for (const LatchTable::Latch& L : table_.Kill(robot)) {
    ++r_.released_on_death;
    env_->OnReleased(L);
    if (L.bonded) BondLost(L.a, L.sa, L.b, L.sb);
    SendLatch(L.a, L.sa, L.b, L.sb, L.id, 3);
    SendLatch(L.b, L.sb, L.a, L.sa, L.id, 3);
  }
}

bool Host::AllGivenUp(int host) const {
  const int first = host * c_.robots_per_host, last = std::min(c_.modules, first + c_.robots_per_host);
  for (int r = first; r < last; ++r) {
    if (table_.alive(r)) return false;
  }
  return true;
}

void Host::PublishRoster() {
  for (int first = 0; first < hosts_; first += bus::kRosterBlock) {
    const int n = std::min(bus::kRosterBlock, hosts_ - first);
    std::vector<uint8_t> guids(static_cast<size_t>(n) * 16);
    for (int k = 0; k < n; ++k) std::memcpy(guids.data() + 16 * k, host_pp_[first + k]->v, 16);
    flotilla_dds_Roster r{};
    r.run_id = c_.run_id;
    r.first_host = static_cast<uint32_t>(first);
    r.participants._buffer = guids.data();
    r.participants._length = r.participants._maximum = static_cast<uint32_t>(guids.size());
    r.participants._release = false;
    if (const dds_return_t rc = dds_write(roster_w_.get(), &r); rc != DDS_RETCODE_OK) {
      spdlog::warn("cannot write the roster: {}", dds_strretcode(rc));
    }
  }
}

void Host::PublishRunInfo() {
  flotilla_dds_RunInfo info{};
  info.run_id = c_.run_id;
  info.plan._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(c_.run_info.data()));
  info.plan._length = info.plan._maximum = static_cast<uint32_t>(c_.run_info.size());
  info.plan._release = false;
  if (const dds_return_t rc = dds_write(info_w_.get(), &info); rc != DDS_RETCODE_OK) {
    spdlog::warn("cannot write the run's description: {}", dds_strretcode(rc));
  }
}

}  // namespace flotilla::world::host
