#include "monitor/observations.h"

#include <algorithm>

namespace flotilla::monitor {

namespace {
constexpr uint32_t kMaxId = 1u << 24;
double ToS(int64_t ns) { return static_cast<double>(ns) * 1e-9; }
int Id(uint32_t v) { return v < kMaxId ? static_cast<int>(v) : -1; }
}  // namespace

RobotObs ToObs(const pb::RobotStatus& s) {
  RobotObs r;
  r.robot = Id(s.robot_id());
  r.label = {s.label_a(), static_cast<uint16_t>(std::min<uint32_t>(s.label_n(), 0xFFFF))};
  r.latched = static_cast<uint8_t>(s.latched_mask());
  r.bonded = static_cast<uint8_t>(s.bonded_mask());
  r.peer.fill(-1);
  r.peer_slot.fill(0);
  for (const pb::Peer& p : s.peer()) {
    if (p.slot() < 1 || p.slot() > static_cast<uint32_t>(kMaxSlots)) continue;
    r.peer[p.slot() - 1] = Id(p.robot());
    r.peer_slot[p.slot() - 1] = static_cast<int>(std::min<uint32_t>(p.peer_slot(), 255));
  }
  r.busy = s.busy();
  r.committed = s.committed();
  r.aborted = s.aborted();
  r.t = ToS(s.sim_time_ns());
  r.seq = s.seq();
  r.bus_hop_us = s.bus_hop_us();
  r.ended = s.ended();
  return r;
}

RuleObs ToObs(const pb::RuleEvent& e, double wall_s) {
  RuleObs r;
  r.robot = Id(e.robot());
  r.txn = e.txn();
  r.kind = static_cast<int>(std::min<uint32_t>(e.kind(), 255));
  r.rule = e.rule();
  r.coordinator = e.coordinator();
  r.slot = static_cast<int>(std::min<uint32_t>(e.slot(), 255));
  r.peer = Id(e.peer());
  r.before = {e.before_a(), static_cast<uint16_t>(std::min<uint32_t>(e.before_n(), 0xFFFF))};
  r.after = {e.after_a(), static_cast<uint16_t>(std::min<uint32_t>(e.after_n(), 0xFFFF))};
  r.t = ToS(e.sim_time_ns());
  r.wall_s = wall_s;
  return r;
}

WorldObs ToObs(const pb::WorldStatus& s) {
  WorldObs w;
  w.run_id = s.run_id();
  w.state = static_cast<int>(std::min<uint32_t>(s.state(), 255));
  w.reason = static_cast<int>(std::min<uint32_t>(s.reason(), 255));
  w.t = ToS(s.sim_time_ns());
  w.real_time_factor = s.real_time_factor();
  w.expected = static_cast<int>(std::min(s.robots_expected(), kMaxId));
  w.discovered = static_cast<int>(std::min(s.robots_discovered(), kMaxId));
  w.alive = static_cast<int>(std::min(s.robots_alive(), kMaxId));
  w.yield = static_cast<int>(std::min(s.yield(), kMaxId));
  w.max_yield = static_cast<int>(std::min(s.max_yield(), kMaxId));
  w.encounters = s.encounters();
  w.contacts = s.contacts();
  w.links = s.links();
  w.unlinks = s.unlinks();
  w.wrong_structures = s.wrong_structures();
  w.bonds_lost = s.bonds_lost();
  w.timeout_releases = s.timeout_releases();
  w.stale_firings = s.stale_firings();
  w.label_resets = s.label_resets();
  w.halves = s.halves();
  return w;
}

}  // namespace flotilla::monitor
