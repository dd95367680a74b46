#include "agent/sample_checks.h"

#include "idl/bus.h"

namespace flotilla::agent {

const char* ClockProblem(const flotilla_dds_Clock& s) {
  if (s.state > bus::kPaused || !(s.real_time_factor > 0) || !(s.real_time_factor <= bus::kMaxRealTimeFactor) ||
      s.sim_time_ns < 0 || s.anchor_sim_ns < 0) {
    return "impossible state, time or factor";
  }
  return nullptr;
}

const char* TimeGrantProblem(int hosts, const flotilla_dds_TimeGrant& g) {
  if (g.links_to._length != static_cast<uint32_t>(hosts) || g.latches_to._length != static_cast<uint32_t>(hosts) ||
      (hosts > 0 && (!g.links_to._buffer || !g.latches_to._buffer))) {
    return "counts not one per process";
  }
  if (g.round == 0 || g.time_ns < 0) return "impossible round or time";
  return nullptr;
}

const char* RosterProblem(int hosts, const flotilla_dds_Roster& r) {
  const uint32_t n = r.participants._length / 16;
  if (r.participants._length % 16 != 0 || n == 0 || n > static_cast<uint32_t>(bus::kRosterBlock) ||
      !r.participants._buffer) {
    return "not whole participant ids, or too many";
  }
  if (r.first_host % bus::kRosterBlock != 0 ||
      (hosts > 0 && static_cast<uint64_t>(r.first_host) + n > static_cast<uint64_t>(hosts))) {
    return "processes out of range";
  }
  return nullptr;
}

const char* TimeReportProblem(int hosts, const flotilla_dds_TimeReport& r) {
  if (r.host >= static_cast<uint32_t>(hosts)) return "process out of range";
  if (r.links_to._length != static_cast<uint32_t>(hosts) || (hosts > 0 && !r.links_to._buffer)) {
    return "counts not one per process";
  }
  if (r.round == 0 || r.next_ns < 0 || r.sent_ns < 0) return "impossible round or time";
  return nullptr;
}

const char* LatchStateProblem(const SampleLimits& limits, const HostedRobots& here, const flotilla_dds_LatchState& s) {
  if (!here.Hosts(s.robot) || !limits.Connector(s.slot) || !limits.Robot(s.peer) || s.peer == s.robot ||
      !limits.Connector(s.peer_slot) || s.state < 1 || s.state > 3 || s.contact == 0) {
    return "robot, connector or state out of range";
  }
  return nullptr;
}

const char* LinkMessageProblem(const SampleLimits& limits, const HostedRobots& here,
                               const flotilla_dds_LinkMessage& s) {
  const bool src_here = limits.Robot(s.src) && static_cast<int>(s.src) / here.robots_per_host == here.host;
  if (!here.Hosts(s.dst) || !limits.Connector(s.dst_slot) || !limits.Robot(s.src) || src_here ||
      !limits.Connector(s.src_slot)) {
    return "robot or connector out of range";
  }
  if (s.type > static_cast<uint8_t>(MsgType::kUnlocked) || s.kind > static_cast<uint8_t>(TxnKind::kUnlink) ||
      s.reason > static_cast<uint8_t>(RejectReason::kAbort) || !limits.LabelA(s.label_a) ||
      !limits.ConnectorOrNone(s.label_h) || (s.rule != 0 && !limits.Rule(s.rule))) {
    return "impossible message, label or rule";
  }
  return nullptr;
}

const char* StatusProblem(const SampleLimits& limits, const flotilla_dds_RobotStatus& s) {
  if (s.connectors != limits.connectors() || !limits.LabelA(s.label_a) || !limits.ConnectorOrNone(s.label_n)) {
    return "impossible label or connectors";
  }
  return nullptr;
}

const char* LatchRequestProblem(const SampleLimits& limits, const flotilla_dds_LatchRequest& q) {
  if (!limits.Connector(q.slot) || q.reason > 2) return "connector or reason out of range";
  return nullptr;
}

const char* RuleEventProblem(const SampleLimits& limits, const flotilla_dds_RuleEvent& e) {
  const bool reset = e.kind == bus::kResetEvent;
  const bool labels = limits.LabelA(e.before_a) && limits.ConnectorOrNone(e.before_n) &&
                      (reset || (limits.LabelA(e.after_a) && limits.ConnectorOrNone(e.after_n)));
  if (e.kind > bus::kResetEvent || !labels ||
      (!reset && (!limits.Rule(e.rule) || !limits.Connector(e.slot) || !limits.Robot(e.peer)))) {
    return "impossible kind, rule, label or connector";
  }
  return nullptr;
}

const char* RelayProblem(const SampleLimits& limits, const flotilla_dds_LinkMessage& m) {
  if (!limits.Robot(m.src) || !limits.Robot(m.dst) || m.src == m.dst || !limits.Connector(m.dst_slot) ||
      !limits.Connector(m.src_slot)) {
    return "robot or connector out of range";
  }
  return nullptr;
}

Message MessageOf(const flotilla_dds_LinkMessage& s) {
  Message m;
  m.type = static_cast<MsgType>(s.type);
  m.kind = static_cast<TxnKind>(s.kind);
  m.txn = s.txn;
  m.label = {s.label_a, s.label_h};
  m.rule = s.rule;
  m.swapped = s.swapped;
  m.reason = static_cast<RejectReason>(s.reason);
  m.lock = s.lock;
  return m;
}

Effects::Applied AppliedOf(const flotilla_dds_RuleEvent& e) {
  Effects::Applied ap;
  ap.txn = e.txn;
  ap.kind = static_cast<TxnKind>(e.kind);
  ap.rule = e.rule;
  ap.swapped = e.swapped;
  ap.coordinator = e.coordinator;
  ap.slot = e.slot;
  ap.before = {e.before_a, e.before_n};
  ap.after = {e.after_a, e.after_n};
  return ap;
}

}  // namespace flotilla::agent
