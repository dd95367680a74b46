#include "world/world_host_core.h"

namespace flotilla::world::host {

WorldReport Host::RunVirtual(const std::atomic<bool>& stop) {
  double next_sample = 0;
  std::vector<Touch> touches;
  int64_t horizon = 0;  // the first round, at 0, has every process report its next event
  int64_t last_clock = 0, last_status = 0, last_pose = 0;
  spdlog::info("virtual time: rounds granted as fast as the processes report");
  const int64_t limit = c_.time_limit_s > 0 ? ToNs(c_.time_limit_s) : INT64_MAX;
  for (;;) {
    // The world's own events up to the horizon (for a bounded wall time,
    // so that the bus is served); a robot told something makes a round
    // at that time.
    const uint64_t told = vt_.latches_written;
    const int64_t wall = bus::MonotonicNs();
    bool more = false;
    for (int n = 1; NextWorldEvent() <= std::min(horizon, limit) && vt_.latches_written == told; ++n) {
      StepWorldEvent(touches);
      if ((n & 63) == 0 && bus::MonotonicNs() - wall > kMaxCatchUpNs) {
        more = true;
        break;
      }
    }
    int64_t at = horizon;
    if (vt_.latches_written != told) {
      at = sim_;
      while (NextWorldEvent() == at) StepWorldEvent(touches);
      more = false;
    }
    if (!more && at > limit) {
      sim_ = std::max(sim_, limit);
      Sample(next_sample);
      return Finish(WorldEnd::kTimeLimit);
    }
    if (!more) sim_ = std::max(sim_, at);
    Sample(next_sample);
    // Between rounds: the bus, the run's controls (a pause holds the next
    // grant), the stop conditions.
    do {
      TakeStatus();
      TakeControl();
      TakeRunInfo();
      Serve(last_clock, last_status, last_pose);
      if (stop.load() || stop_requested_) return Finish(WorldEnd::kStopped);
      if (paused_) dds_waitset_wait(ws_.get(), nullptr, 0, kMaxWaitNs);
    } while (paused_);
    const int target = TargetYield();
    if (target > 0 && table_.assemblies().yield() >= target) return Finish(WorldEnd::kTargetYield);
    if (more) continue;  // the world's own events go on first
    // Live interventions at this round's time, before its grant (a kill's
    // releases in it); only at a time no round has run at yet, so that every
    // hop sent at or after that time takes the new link.
    if (sim_ > vt_.last_grant_ns) CarryLive();
    // The round.
    const int64_t granted = bus::MonotonicNs();
    Grant();
    while (!RoundDone()) {
      dds_waitset_wait(ws_.get(), nullptr, 0, kMaxWaitNs);
      TakeReports();
      TakeRequests();
      TakeEvents();
      TakeStatus();
      TakeControl();
      Serve(last_clock, last_status, last_pose);
      if (stop.load() || stop_requested_) return Finish(WorldEnd::kStopped);
    }
    r_.rounds.wall_s += ToS(bus::MonotonicNs() - granted);
    const uint64_t before = vt_.latches_written;
    ApplyRound();
    Track();
    // The next round: at once if a robot was told something, else when
    // the first process has something due.
    horizon = vt_.latches_written != before ? sim_ : ProcessesNext();
  }
}

bool Host::Living(int host) const {
  for (int r = host * c_.robots_per_host; r < std::min(c_.modules, (host + 1) * c_.robots_per_host); ++r) {
    if (table_.alive(r)) return true;
  }
  return false;
}

void Host::Grant() {
  ++vt_.round;
  std::fill(vt_.links_to.begin(), vt_.links_to.end(), 0);
  for (const VirtualTime::HostRound& h : vt_.hosts) {
    for (size_t k = 0; k < h.links_to.size(); ++k) vt_.links_to[k] += h.links_to[k];
  }
  CountRound();
  flotilla_dds_TimeGrant g{};
  g.run_id = c_.run_id;
  g.round = vt_.round;
  g.time_ns = sim_;
  g.interventions = vt_.live_written;
  vt_.last_grant_ns = sim_;
  g.links_to._buffer = vt_.links_to.data();
  g.links_to._length = g.links_to._maximum = static_cast<uint32_t>(vt_.links_to.size());
  g.latches_to._buffer = vt_.latches_to.data();
  g.latches_to._length = g.latches_to._maximum = static_cast<uint32_t>(vt_.latches_to.size());
  // A process with nothing new to receive and nothing due by then sits the
  // round out (it decides so from the grant as the world does here): most
  // rounds concern the two robots of one contact. The grant goes only to
  // the partitions of the processes it concerns.
  std::vector<char> to(grant_w_.size(), 0);
  for (size_t h = 0; h < vt_.hosts.size(); ++h) {
    VirtualTime::HostRound& x = vt_.hosts[h];
    x.involved = vt_.links_to[h] != x.granted_links || vt_.latches_to[h] != x.granted_latches || x.next_ns <= sim_;
    if (x.doomed) {  // it dies at this grant, as its plan says; no one waits for it
      to[h / static_cast<size_t>(c_.mailbox_group)] = 1;
      x.doomed = false;
    }
    if (!x.involved) continue;
    if (Living(static_cast<int>(h))) {
      ++r_.rounds.processes;
      to[h / static_cast<size_t>(c_.mailbox_group)] = 1;
    }
    x.granted_links = vt_.links_to[h];
    x.granted_latches = vt_.latches_to[h];
  }
  for (size_t m = 0; m < grant_w_.size(); ++m) {
    if (!to[m]) continue;
    if (const dds_return_t rc = dds_write(grant_w_[m].get(), &g); rc != DDS_RETCODE_OK) {
      spdlog::warn("cannot write a time grant: {}", dds_strretcode(rc));
    }
  }
}

// What this round delivers: the link messages and latch states sent since
// the last grant, and the processes it wakes (counted below, by `involved`).
void Host::CountRound() {
  uint64_t delivered = 0;
  for (uint64_t n : vt_.links_to) delivered += n;
  for (uint64_t n : vt_.latches_to) delivered += n;
  ++r_.rounds.rounds;
  r_.rounds.events += delivered - vt_.delivered;
  vt_.delivered = delivered;
}

bool Host::RoundDone() const {
  for (int h = 0; h < hosts_; ++h) {
    const VirtualTime::HostRound& x = vt_.hosts[static_cast<size_t>(h)];
    if (!Living(h) || !x.involved) continue;
    if (x.round < vt_.round || vt_.requests_in[static_cast<size_t>(h)] < x.requests ||
        vt_.events_in[static_cast<size_t>(h)] < x.events) {
      return false;
    }
  }
  return true;
}

void Host::TakeReports() {
  bus::TakeLoaned<flotilla_dds_TimeReport>(report_r_.get(), [&](const flotilla_dds_TimeReport& s,
                                                             const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    if (s.run_id != c_.run_id) {
      rejected_.Count("time report", "of another run");
      return;
    }
    if (const char* why = agent::TimeReportProblem(hosts_, s)) {
      rejected_.Count("time report", why);
      return;
    }
    const bus::Sender* from = report_s_.Of(info.publication_handle);
    const std::optional<dds_guid_t>& bound = host_pp_[s.host];
    if (!from || !bound || !bus::SameParticipant(from->participant, *bound)) {
      rejected_.Count("time report", "not from the process it names");
      return;
    }
    VirtualTime::HostRound& h = vt_.hosts[s.host];
    if (s.round <= h.round || s.round > vt_.round) {
      rejected_.Count("time report", "not of a round granted since its last");
      return;
    }
    h.round = s.round;
    h.next_ns = s.next_ns;
    h.sent_ns = s.sent_ns;
    h.requests = s.requests;
    h.events = s.events;
    std::copy(s.links_to._buffer, s.links_to._buffer + s.links_to._length, h.links_to.begin());
  });
}

void Host::ApplyRound() {
  auto by_host = [&](const auto& a, const auto& b) { return HostOf(a.robot) < HostOf(b.robot); };
  std::stable_sort(vt_.events.begin(), vt_.events.end(), by_host);
  std::stable_sort(vt_.requests.begin(), vt_.requests.end(), by_host);
  r_.rounds.events += vt_.events.size() + vt_.requests.size();
  for (const flotilla_dds_RuleEvent& e : vt_.events) ApplyEvent(e);
  for (const flotilla_dds_LatchRequest& q : vt_.requests) ApplyRequest(q);
  vt_.events.clear();
  vt_.requests.clear();
}

void Host::ApplyLateEvents() {
  for (const flotilla_dds_RuleEvent& e : vt_.events) ApplyEvent(e);
  vt_.events.clear();
}

int64_t Host::ProcessesNext() const {
  int64_t t = INT64_MAX;
  for (int h = 0; h < hosts_; ++h) {
    if (!Living(h)) continue;
    const VirtualTime::HostRound& x = vt_.hosts[static_cast<size_t>(h)];
    t = std::min(t, x.next_ns);
    if (x.round == vt_.round) t = std::min(t, x.sent_ns);
  }
  return std::max(t, sim_);
}

void Host::StepWorldEvent(std::vector<Touch>& touches) {
  const int64_t te = ToNs(env_->next_time());
  const int64_t td = deadlines_.empty() ? INT64_MAX : deadlines_.top().first;
  const int64_t ti = NextIntervention();
  // An intervention first at its time: what happens then happens to the
  // swarm as it changed.
  if (ti <= te && ti <= td) {
    sim_ = ti;
    Intervene();
    Track();
    return;
  }
  sim_ = std::min(te, td);
  if (te <= td) {
    touches.clear();
    if (env_->Step(table_, touches)) ++r_.encounters;
    for (const Touch& x : touches) {
      if (table_.CanOpen(x.a, x.sa, x.b, x.sb)) OpenContact(x);
    }
  } else {
    const uint64_t id = deadlines_.top().second;
    deadlines_.pop();
    const LatchTable::Latch* L = table_.Find(id);
    if (L && !L->bonded) {
      ++r_.timeout_releases;
      ReleaseLatch(id, false);
    }
  }
  Track();
}

}  // namespace flotilla::world::host
