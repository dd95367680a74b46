#include "agent/robot_host_core.h"

namespace flotilla::agent::host {

// What came of a controller's event, written out in order: its halves
// applied and label resets (rule events), its messages (over the emulated
// link), its latch requests, its timers.
void Host::ApplyEffects(int r, Effects& out) {
  Robot& robot = robots_[r];
  const int64_t now = Now();
  WriteRuleEvents(robot, out, now);
  for (const Effects::Send& s : out.sends) SendOverTheLink(robot, s, now);
  WriteLatchRequests(robot, out, now);
  for (const Effects::Timer& t : out.timers) timers_.push({now + ToNs(t.delay_s), seq_++, r, t.id});
  robot.dirty = true;
}

void Host::WriteRuleEvents(Robot& robot, const Effects& out, int64_t now) {
  const uint32_t id = robot.c.id();
  for (const Effects::Applied& ap : out.applied) {
    flotilla_dds_RuleEvent e{};
    e.robot = id;
    e.txn = ap.txn;
    e.kind = static_cast<uint8_t>(ap.kind);
    e.rule = ap.rule;
    e.swapped = ap.swapped;
    e.coordinator = ap.coordinator;
    e.slot = static_cast<uint8_t>(ap.slot);
    e.peer = robot.ports[ap.slot].peer;
    e.before_a = ap.before.a;
    e.before_n = ap.before.n;
    e.after_a = ap.after.a;
    e.after_n = ap.after.n;
    e.sim_time_ns = now;
    e.seq = ++event_seq_;
    ++stats_.halves;
    WriteEvent(e);
  }
  for (const Effects::Reset& x : out.resets) {
    flotilla_dds_RuleEvent e{};
    e.robot = id;
    e.kind = bus::kResetEvent;
    e.before_a = x.before.a;
    e.before_n = x.before.n;
    e.sim_time_ns = now;
    e.seq = ++event_seq_;
    spdlog::info("robot {} takes its initial label again (it was ({},{}))", id, x.before.a, x.before.n);
    WriteEvent(e);
  }
}

// One message, as many times as the emulated link delivers it (lost: none;
// duplicated: twice), each with the simulated time it arrives at.
void Host::SendOverTheLink(Robot& robot, const Effects::Send& s, int64_t now) {
  Port& p = robot.ports[s.slot];
  if (p.contact == 0) return;  // no latch: the message goes nowhere
  ++stats_.messages_sent;
  const uint32_t id = robot.c.id();
  const int peer_host = static_cast<int>(p.peer) / c_.robots_per_host;
  const LinkOptions& link = link_schedule_.At(ToS(now), id, p.peer);
  for (double t : p.dir.Send(ToS(now), link, robot.rng)) {
    flotilla_dds_LinkMessage m{};
    m.dst = p.peer;
    m.dst_slot = static_cast<uint8_t>(p.peer_slot);
    m.src = id;
    m.src_slot = static_cast<uint8_t>(s.slot);
    m.contact = p.contact;
    m.deliver_ns = ToNs(t);
    m.delay_ns = m.deliver_ns - now;
    m.seq = ++send_seq_[peer_host];
    m.type = static_cast<uint8_t>(s.msg.type);
    m.kind = static_cast<uint8_t>(s.msg.kind);
    m.txn = s.msg.txn;
    m.label_a = s.msg.label.a;
    m.label_h = s.msg.label.h;
    m.rule = s.msg.rule;
    m.swapped = s.msg.swapped;
    m.reason = static_cast<uint8_t>(s.msg.reason);
    m.lock = s.msg.lock;
    m.sent_wall_ns = WallNs();
    m.round = vt_round_;
    if (peer_host == c_.host) {
      // A robot of this process (scaling mode): handed over in memory,
      // as composable nodes do; the emulated link still sets its arrival.
      // (Cyclone would also deadlock writing to this reader from its own
      // listener.)
      OnLink(m);
      continue;
    }
    spdlog::trace("robot {}:{} sends type {} kind {} txn {:x} reason {} to {}:{} over contact {}", id, s.slot,
                  m.type, m.kind, m.txn, m.reason, m.dst, m.dst_slot, m.contact);
    const dds_entity_t w = LinkWriter(peer_host);
    if (w == relay_w_.get()) ++stats_.relayed;
    if (Write(w, &m, "link message") && c_.virtual_time) {
      ++links_to_[static_cast<size_t>(peer_host)];
      round_sent_ns_ = std::min(round_sent_ns_, m.deliver_ns);
    }
  }
}

// Keep or release: an unlink's participant says so (reason 1).
void Host::WriteLatchRequests(const Robot& robot, const Effects& out, int64_t now) {
  const bool unlink_done = std::any_of(out.applied.begin(), out.applied.end(), [](const Effects::Applied& ap) {
    return ap.kind == TxnKind::kUnlink && !ap.coordinator;
  });
  for (const Effects::Latch& l : out.latches) {
    const Port& p = robot.ports[l.slot];
    if (p.contact == 0) continue;
    flotilla_dds_LatchRequest q{};
    q.robot = robot.c.id();
    q.slot = static_cast<uint8_t>(l.slot);
    q.contact = p.contact;
    q.keep = l.keep;
    q.reason = l.keep ? 0 : (unlink_done ? 1 : 2);
    q.sim_time_ns = now;
    if (Write(request_w_.get(), &q, "latch request")) ++requests_out_;
  }
}

bool Host::MayAnnounce(int64_t start) {
  if (WritersMatched()) return true;
  if (ToS(WallNs() - start) < c_.observer_wait_s + 1) return false;
  spdlog::warn("after {:.0f} s, rule events reach {} readers, not the world and {} monitors: the robots announce "
               "themselves anyway",
               c_.observer_wait_s + 1, bus::MatchedReaders(event_w_.get()), c_.observers);
  return true;
}

void Host::PublishStatus(int r) {
  Robot& robot = robots_[r];
  flotilla_dds_RobotStatus s{};
  s.robot_id = robot.c.id();
  s.label_a = robot.c.label().a;
  s.label_n = static_cast<uint8_t>(robot.c.label().n);
  for (int k = 0; k < 8; ++k) s.peer[k] = bus::kNoRobot;
  for (size_t k = 1; k < robot.ports.size() && k <= 8; ++k) {
    const Port& p = robot.ports[k];
    if (p.contact == 0) continue;
    s.latched_mask = static_cast<uint8_t>(s.latched_mask | (1u << (k - 1)));
    if (robot.c.bonded(static_cast<int>(k))) s.bonded_mask = static_cast<uint8_t>(s.bonded_mask | (1u << (k - 1)));
    s.peer[k - 1] = p.peer;
    s.peer_slot[k - 1] = static_cast<uint8_t>(p.peer_slot);
  }
  s.bus_hop_us = last_bus_hop_us_;
  s.connectors = static_cast<uint16_t>(robot.ports.size() - 1);
  s.sim_time_ns = Now();
  s.seq = ++robot.status_seq;
  s.busy = robot.c.busy();
  s.committed = static_cast<uint32_t>(robot.c.counters().committed);
  s.aborted = static_cast<uint32_t>(robot.c.counters().aborted);
  s.hops = static_cast<uint32_t>(robot.hops);
  s.late_hops = static_cast<uint32_t>(robot.late_hops);
  Write(status_w_.get(), &s, "robot status");
  robot.dirty = false;
}

bool Host::Write(dds_entity_t w, const void* sample, const char* what) {
  const dds_return_t rc = dds_write(w, sample);
  if (rc != DDS_RETCODE_OK) spdlog::warn("cannot write a {}: {}", what, dds_strretcode(rc));
  return rc == DDS_RETCODE_OK;
}

}  // namespace flotilla::agent::host
