#include "world/world_host_core.h"

namespace flotilla::world::host {

void Host::OpenContact(const Touch& t) {
  const uint64_t id = table_.Open(t.a, t.sa, t.b, t.sb);
  env_->OnOpened(*table_.Find(id));
  deadlines_.push({sim_ + ToNs(c_.latch_timeout_s), id});
  SendLatch(t.a, t.sa, t.b, t.sb, id, 1);
  SendLatch(t.b, t.sb, t.a, t.sa, id, 1);
}

void Host::ReleaseLatch(uint64_t id, bool unlink) {
  auto L = table_.Release(id);
  if (!L) return;
  env_->OnReleased(*L);
  if (L->bonded && !unlink) BondLost(L->a, L->sa, L->b, L->sb);
  SendLatch(L->a, L->sa, L->b, L->sb, id, 3);
  SendLatch(L->b, L->sb, L->a, L->sa, id, 3);
}

void Host::BondLost(int a, int sa, int b, int sb) {
  recorder_.OnBondLost(ToS(sim_), a, sa, b, sb);
  flotilla_dds_RuleEvent e{};
  e.robot = static_cast<uint32_t>(a);
  e.kind = bus::kBondLostEvent;
  e.slot = static_cast<uint8_t>(sa);
  e.peer = static_cast<uint32_t>(b);
  e.before_n = static_cast<uint16_t>(sb);  // the peer's connector
  e.sim_time_ns = sim_;
  e.seq = ++loss_seq_;
  dds_write(loss_w_.get(), &e);
}

void Host::RobotEvent(int robot, uint8_t kind, int64_t sim_ns) {
  flotilla_dds_RuleEvent e{};
  e.robot = static_cast<uint32_t>(robot);
  e.kind = kind;
  e.peer = bus::kNoRobot;
  e.sim_time_ns = sim_ns;
  e.seq = ++loss_seq_;
  dds_write(loss_w_.get(), &e);
}

void Host::SendLatch(int robot, int slot, int peer, int peer_slot, uint64_t id, uint8_t state) {
  if (!table_.alive(robot) && state != 3) return;
  flotilla_dds_LatchState s{};
  s.robot = static_cast<uint32_t>(robot);
  s.slot = static_cast<uint8_t>(slot);
  s.peer = static_cast<uint32_t>(peer);
  s.peer_slot = static_cast<uint8_t>(peer_slot);
  s.contact = id;
  s.state = state;
  s.sim_time_ns = sim_;
  const int host = robot / c_.robots_per_host;
  const dds_return_t rc = dds_write(latch_w_[host / c_.mailbox_group].get(), &s);
  if (rc == DDS_RETCODE_OK && c_.virtual_time) {
    ++vt_.latches_to[static_cast<size_t>(host)];
    ++vt_.latches_written;
  }
  if (rc != DDS_RETCODE_OK && table_.alive(robot)) {
    spdlog::warn("cannot write a latch state to robot {}: {}", robot, dds_strretcode(rc));
  }
}

void Host::TakeRequests() {
  bus::TakeAll<flotilla_dds_LatchRequest>(
      request_r_.get(), [&](const flotilla_dds_LatchRequest& q, const dds_sample_info_t& info) {
        if (!info.valid_data || !FromRobotsHost(request_s_, info, q.robot, "latch request")) return;
        if (c_.virtual_time) ++vt_.requests_in[static_cast<size_t>(HostOf(q.robot))];
        if (const char* why = agent::LatchRequestProblem(limits_, q)) {
          rejected_.Count("latch request", why);
          return;
        }
        if (c_.virtual_time) {
          vt_.requests.push_back(q);
        } else {
          ApplyRequest(q);
        }
      });
}

void Host::ApplyRequest(const flotilla_dds_LatchRequest& q) {
  if (!table_.alive(static_cast<int>(q.robot))) return;
  const int robot = static_cast<int>(q.robot);
  const LatchTable::Latch* L = table_.At(robot, q.slot);
  if (!L || L->id != q.contact) return;  // an old contact's word
  if (!q.keep) {
    ReleaseLatch(q.contact, q.reason == 1);
    return;
  }
  switch (table_.Keep(robot, q.slot, q.contact)) {
    case LatchTable::KeepResult::kBonded: {
      const LatchTable::Latch B = *table_.Find(q.contact);
      env_->OnBonded(B);
      SendLatch(B.a, B.sa, B.b, B.sb, B.id, 2);
      SendLatch(B.b, B.sb, B.a, B.sa, B.id, 2);
      break;
    }
    case LatchTable::KeepResult::kCannotBond: ReleaseLatch(q.contact, false); break;
    default: break;
  }
}

bool Host::EventHolds(const flotilla_dds_RuleEvent& e) {
  if (const char* why = agent::RuleEventProblem(limits_, e)) {
    rejected_.Count("rule event", why);
    return false;
  }
  // Simulated time moves on while an event travels; one from before the
  // run, or from further ahead than a bus hop can explain, is not this
  // run's.
  const int64_t ahead = ToNs(std::max(60.0, 30 * factor_));
  if (e.sim_time_ns < 0 || e.sim_time_ns > Now(bus::MonotonicNs()) + ahead) {
    rejected_.Count("rule event", "time out of the run");
    return false;
  }
  // From the process that hosts the robot (FromRobotsHost): a repeat is
  // its durable history, delivered again after a new match.
  if (!event_seq_[HostOf(e.robot)].Accept(e.seq)) {
    ++r_.events_redelivered;
    return false;
  }
  return true;
}

void Host::TakeEvents() {
  bus::TakeAll<flotilla_dds_RuleEvent>(event_r_.get(), [&](const flotilla_dds_RuleEvent& e,
                                                           const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    // The world's own bond losses, for observers.
    if (const bus::Sender* from = event_s_.Of(info.publication_handle);
        from && bus::SameParticipant(from->participant, self_)) {
      return;
    }
    if (!FromRobotsHost(event_s_, info, e.robot, "rule event")) return;
    if (c_.virtual_time) ++vt_.events_in[static_cast<size_t>(HostOf(e.robot))];
    if (!EventHolds(e)) return;
    if (c_.virtual_time) {
      vt_.events.push_back(e);
    } else {
      ApplyEvent(e);
    }
  });
}

void Host::ApplyEvent(const flotilla_dds_RuleEvent& e) {
  if (e.kind == bus::kResetEvent) {
    recorder_.OnReset(ToS(e.sim_time_ns), static_cast<int>(e.robot));
    return;
  }
  const agent::Effects::Applied ap = agent::AppliedOf(e);
  const int peer = static_cast<int>(e.peer);
  recorder_.OnApplied(static_cast<int>(e.robot), peer, ap, ToS(e.sim_time_ns), table_.assemblies());
}

}  // namespace flotilla::world::host
