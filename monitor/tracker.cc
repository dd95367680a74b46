#include "monitor/tracker.h"

#include <algorithm>
#include <string>

#include "world/update_due.h"

namespace flotilla::monitor {

const char* FaultName(FaultKind k) {
  switch (k) {
    case FaultKind::kWrongStructure: return "wrong_structure";
    case FaultKind::kStaleFiring: return "stale_firing";
    case FaultKind::kLabelReset: return "label_reset";
    case FaultKind::kRobotLost: return "robot_lost";
    case FaultKind::kRobotBack: return "robot_back";
    case FaultKind::kBondLost: return "bond_lost";
    case FaultKind::kIntervention: return "intervention";
  }
  return "fault";
}

Tracker::Tracker(const synth::Ruleset& rules, const synth::Target& target, int modules)
    : rules_(rules),
      target_(target),
      robots_(modules),
      as_(target, modules),
      firings_(rules.rules().size(), 0),
      cause_(modules, 0),
      prop_sim_(1e-3, 8),   // 1 ms .. 1e5 s simulated
      prop_wall_(1e-4, 6),  // 0.1 ms .. 100 s wall
      hop_(1e-6, 6) {       // 1 us .. 1 s
  for (RobotView& r : robots_) {
    r.peer.fill(-1);
    r.peer_slot.fill(0);
  }
}

int Tracker::AssemblyKey(int robot) const {
  const std::vector<int>& m = as_.members(as_.component(robot));
  return *std::min_element(m.begin(), m.end());
}

int Tracker::max_yield() const {
  const int alive = world_seen_ ? world_.alive : modules();
  return alive / target_.size();
}

void Tracker::SetLabel(int robot, synth::Label l, double t) {
  RobotView& v = robots_[robot];
  if (t < v.label_t) return;  // an older report than the one held
  v.label = l;
  v.label_t = t;
}

void Tracker::AddFault(double t, FaultKind k, std::vector<int> robots, std::string detail) {
  faults_.push_back({next_fault_++, t, k, std::move(robots), std::move(detail)});
  if (faults_.size() > kMaxFaults) faults_.pop_front();
}

void Tracker::NoteYield(double t) {
  const int y = as_.yield();
  if (!timeline_.empty() && timeline_.back().second == y) return;
  timeline_.emplace_back(timeline_.empty() ? t : std::max(t, timeline_.back().first), y);
}

void Tracker::OnRobotStatus(const RobotObs& s) {
  if (s.robot < 0 || s.robot >= modules()) return;
  RobotView& v = robots_[s.robot];
  if (s.ended && !v.ended) {
    v.ended = true;
    v.busy = false;
    ++version_;
  }
  // A robot's statuses come in order from one writer; a restarted process
  // starts its sequence again, so a lower number is taken once it was lost.
  if (v.seen && !v.lost && s.seq != 0 && s.seq <= v.seq) return;
  if (v.lost) {
    v.lost = false;
    AddFault(s.t, FaultKind::kRobotBack, {s.robot}, "robot " + std::to_string(s.robot) + " is back");
  }
  v.seen = true;
  v.latched = s.latched;
  v.bonded = s.bonded;
  v.peer = s.peer;
  v.peer_slot = s.peer_slot;
  v.busy = s.busy;
  v.committed = s.committed;
  v.aborted = s.aborted;
  v.seq = s.seq;
  if (s.bus_hop_us != 0 && s.bus_hop_us != v.bus_hop_us) hop_.Add(s.bus_hop_us * 1e-6);
  v.bus_hop_us = s.bus_hop_us;
  SetLabel(s.robot, s.label, s.t);
  Touch(s.t);
  Reconcile(s.robot, s.t);
  ++version_;
}

// Brings the bonds at `robot` in line with what it and its peers report: a
// bond stands while both of its robots claim it.
void Tracker::Reconcile(int robot, double t) {
  const int n = std::min(as_.connectors(), kMaxSlots);
  const RobotView& v = robots_[robot];
  for (int k = 1; k <= n; ++k) {
    const bool claims = !v.lost && (v.bonded >> (k - 1) & 1) != 0;
    const int p = v.peer[k - 1], ps = v.peer_slot[k - 1];
    bool mutual = false;
    if (claims && p >= 0 && p < modules() && p != robot && ps >= 1 && ps <= n) {
      const RobotView& w = robots_[p];
      mutual = w.seen && !w.lost && (w.bonded >> (ps - 1) & 1) != 0 && w.peer[ps - 1] == robot &&
               w.peer_slot[ps - 1] == k;
    }
    const int cur = as_.partner(robot, k);
    if (cur >= 0 && !(mutual && cur == p && as_.partner_slot(robot, k) == ps)) {
      EndCascadesOf(robot);
      as_.Unbond(robot, k);
      ++counts_.bonds_broken;
      ++layout_version_;
    }
    if (!mutual || as_.partner(robot, k) >= 0) continue;
    if (as_.partner(p, ps) >= 0) {  // p's end still holds a bond it no longer claims
      as_.Unbond(p, ps);
      ++counts_.bonds_broken;
    }
    if (as_.component(robot) == as_.component(p) || !as_.Fits(robot, k, p, ps)) {
      ++counts_.inconsistent;  // a cycle or an overlap: the robots disagree with geometry
      continue;
    }
    const uint64_t wrong = as_.wrong_structures();
    as_.Bond(robot, k, p, ps);
    ++counts_.bonds_formed;
    ++layout_version_;
    if (as_.wrong_structures() > wrong) {
      ++counts_.wrong_structures;
      std::vector<int> members = as_.members(as_.component(robot));
      std::sort(members.begin(), members.end());
      AddFault(t, FaultKind::kWrongStructure, members,
               "a wrong structure of " + std::to_string(members.size()) + " modules (the target has " +
                   std::to_string(target_.size()) + ")");
    }
  }
  NoteYield(t);
}

void Tracker::OnRobotLost(int robot, double t) {
  if (robot < 0 || robot >= modules()) return;
  RobotView& v = robots_[robot];
  if (v.lost || v.ended) return;
  if (run_ended()) {
    v.ended = true;
    v.busy = false;
    ++version_;
    return;
  }
  v.lost = true;
  v.busy = false;
  ++counts_.lost;
  EndCascadesOf(robot);
  for (int k = 1; k <= std::min(as_.connectors(), kMaxSlots); ++k) {
    if (as_.partner(robot, k) >= 0) {
      as_.Unbond(robot, k);
      ++counts_.bonds_broken;
      ++layout_version_;
    }
  }
  AddFault(t, FaultKind::kRobotLost, {robot}, "robot " + std::to_string(robot) + " is lost (its liveliness ran out)");
  NoteYield(t);
  ++version_;
}

void Tracker::EndCascadesOf(int robot) {
  auto end = [&](int m) {
    const uint64_t id = cause_[m];
    cause_[m] = 0;
    if (id != 0 && open_.erase(id) > 0) ++cascade_counts_.superseded;
  };
  end(robot);
  for (int m : as_.members(as_.component(robot))) end(m);
}

void Tracker::OnRuleEvent(const RuleObs& e) {
  if (e.robot < 0 || e.robot >= modules()) return;
  const int peer = e.peer >= 0 && e.peer < modules() ? e.peer : -1;
  Touch(e.t);
  ++version_;
  if (e.kind == kResetKind) {
    ++counts_.resets;
    EndCascadesOf(e.robot);
    robots_[e.robot].label = synth::Label{};
    robots_[e.robot].label_t = std::max(robots_[e.robot].label_t, e.t);
    AddFault(e.t, FaultKind::kLabelReset, {e.robot},
             "robot " + std::to_string(e.robot) + " lost a bond without a rule and took the initial label");
    return;
  }
  if (e.kind == kBondLostKind) {
    const int slot = e.slot, peer_slot = e.before.n;
    AddFault(e.t, FaultKind::kBondLost, peer >= 0 ? std::vector<int>{e.robot, peer} : std::vector<int>{e.robot},
             "the bond of robot " + std::to_string(e.robot) + ":" + std::to_string(slot) + " and robot " +
                 std::to_string(e.peer) + ":" + std::to_string(peer_slot) + " was lost without an unlink rule");
    return;
  }
  if (e.kind < 0 || e.kind > 2) return;
  ++counts_.halves;
  if (e.coordinator) {
    if (e.kind == 0) ++counts_.links;
    if (e.kind == 1) ++counts_.updates;
    if (e.kind == 2) ++counts_.unlinks;
    if (e.rule < firings_.size()) ++firings_[e.rule];
  }
  SetLabel(e.robot, e.after, e.t);
  switch (e.kind) {
    case 0: {  // a link opens a cascade (both halves name it by the transaction)
      if (e.txn == 0) break;  // 0 stands for "no cascade"
      auto it = open_.find(e.txn);
      if (it == open_.end()) {
        // A cascade still travelling where this link lands is cut short.
        EndCascadesOf(e.robot);
        if (peer >= 0) EndCascadesOf(peer);
        if (open_.size() >= kMaxOpenCascades) {
          // Links whose bonds never showed (lost statuses): give up the oldest.
          auto oldest = std::min_element(open_.begin(), open_.end(),
                                         [](const auto& x, const auto& y) { return x.second.t0 < y.second.t0; });
          open_.erase(oldest);
          ++cascade_counts_.superseded;
        }
        Cascade c;
        c.t0 = e.t;
        c.wall0 = e.wall_s;
        c.a = e.robot;
        c.b = peer;
        it = open_.emplace(e.txn, c).first;
        ++cascade_counts_.open;
      }
      Cascade& c = it->second;
      c.t0 = std::min(c.t0, e.t);
      c.wall0 = std::min(c.wall0, e.wall_s);
      cause_[e.robot] = e.txn;
      break;
    }
    case 1: {  // an update belongs to the open cascade that set either robot's label
      auto it = open_.find(cause_[e.robot]);
      if (it == open_.end() && peer >= 0) it = open_.find(cause_[peer]);
      if (it == open_.end()) break;
      const uint64_t id = it->first;
      Cascade& c = it->second;
      if (e.coordinator) ++c.updates;
      c.t_last = std::max(c.t_last, e.t);
      c.wall_last = std::max(c.wall_last, e.wall_s);
      cause_[e.robot] = id;
      break;
    }
    default:  // an unlink changes the sub-assembly under any cascade
      EndCascadesOf(e.robot);
      break;
  }
}

void Tracker::Settle() {
  auto label_of = [&](int v) { return robots_[v].label; };
  for (auto it = open_.begin(); it != open_.end();) {
    Cascade& c = it->second;
    const bool gone = c.a < 0 || c.b < 0 || robots_[c.a].lost || robots_[c.b].lost;
    if (gone) {
      ++cascade_counts_.superseded;
      it = open_.erase(it);
      continue;
    }
    // Done once the link's bond is seen and no update is due around it.
    if (as_.component(c.a) != as_.component(c.b) || world::UpdateDue(rules_, as_, c.a, label_of)) {
      ++it;
      continue;
    }
    if (c.updates == 0) {
      ++cascade_counts_.no_update;
      prop_sim_.Add(0);
      prop_wall_.Add(0);
    } else {
      prop_sim_.Add(c.t_last - c.t0);
      prop_wall_.Add(c.wall_last - c.wall0);
    }
    ++cascade_counts_.done;
    for (int m : as_.members(as_.component(c.a))) {
      if (cause_[m] == it->first) cause_[m] = 0;
    }
    it = open_.erase(it);
    ++version_;
  }
}

void Tracker::OnPoses(int first, std::span<const double> x, std::span<const double> y, std::span<const double> yaw) {
  const size_t n = std::min({x.size(), y.size(), yaw.size()});
  for (size_t k = 0; k < n; ++k) {
    const int r = first + static_cast<int>(k);
    if (r < 0 || r >= modules()) return;
    RobotView& v = robots_[r];
    v.has_pose = true;
    v.x = x[k];
    v.y = y[k];
    v.yaw = yaw[k];
  }
}

void Tracker::OnIntervention(double t, const std::string& description) {
  Touch(t);
  AddFault(t, FaultKind::kIntervention, {}, description);
  ++version_;
}

void Tracker::OnWorldStatus(const WorldObs& w) {
  if (world_seen_ && w.run_id == world_.run_id) {
    // One entry for each rise of the world's count (it reports at 5 Hz; bond
    // losses come one by one, as rule events of kind 4).
    auto rise = [](uint64_t from, uint64_t to) {
      return to > from ? (to - from == 1 ? std::string() : std::to_string(to - from) + " x ") : std::string("-");
    };
    if (const std::string k = rise(world_.stale_firings, w.stale_firings); k != "-") {
      AddFault(w.t, FaultKind::kStaleFiring, {},
               k + "a link rule fired on a label that an update had not reached (the world's count: " +
                   std::to_string(w.stale_firings) + ")");
    }

  }
  world_ = w;
  world_seen_ = true;
  Touch(w.t);
  ++version_;
}

void Tracker::Save(pb::TrackerState* out) const {
  out->set_links(counts_.links);
  out->set_unlinks(counts_.unlinks);
  out->set_updates(counts_.updates);
  out->set_resets(counts_.resets);
  out->set_halves(counts_.halves);
  out->set_bonds_formed(counts_.bonds_formed);
  out->set_bonds_broken(counts_.bonds_broken);
  out->set_inconsistent(counts_.inconsistent);
  out->set_wrong_structures(counts_.wrong_structures);
  out->set_lost(counts_.lost);
  for (uint64_t f : firings_) out->add_firings(f);
  for (const auto& [t, y] : timeline_) {
    out->add_yield_t(t);
    out->add_yield_v(static_cast<uint32_t>(y));
  }
  for (const Fault& f : faults_) {
    pb::TrackerState::Fault* o = out->add_fault();
    o->set_index(f.index);
    o->set_t(f.t);
    o->set_kind(static_cast<uint32_t>(f.kind));
    for (int r : f.robots) o->add_robots(static_cast<uint32_t>(r));
    o->set_detail(f.detail);
  }
  out->set_fault_count(next_fault_);
  out->set_cascades_open(cascade_counts_.open);
  out->set_cascades_done(cascade_counts_.done);
  out->set_cascades_no_update(cascade_counts_.no_update);
  out->set_cascades_superseded(cascade_counts_.superseded);
  prop_sim_.Save(out->mutable_propagation_sim());
  prop_wall_.Save(out->mutable_propagation_wall());
  hop_.Save(out->mutable_bus_hop());
}

void Tracker::Restore(const pb::TrackerState& in) {
  counts_.links = in.links();
  counts_.unlinks = in.unlinks();
  counts_.updates = in.updates();
  counts_.resets = in.resets();
  counts_.halves = in.halves();
  counts_.bonds_formed = in.bonds_formed();
  counts_.bonds_broken = in.bonds_broken();
  counts_.inconsistent = in.inconsistent();
  counts_.wrong_structures = in.wrong_structures();
  counts_.lost = in.lost();
  for (size_t i = 0; i < firings_.size(); ++i) {
    firings_[i] = i < static_cast<size_t>(in.firings_size()) ? in.firings(static_cast<int>(i)) : 0;
  }
  timeline_.clear();
  for (int i = 0; i < std::min(in.yield_t_size(), in.yield_v_size()); ++i) {
    timeline_.emplace_back(in.yield_t(i), static_cast<int>(in.yield_v(i)));
  }
  NoteYield(now_);
  faults_.clear();
  for (const pb::TrackerState::Fault& f : in.fault()) {
    if (faults_.size() >= kMaxFaults) break;
    Fault o;
    o.index = f.index();
    o.t = f.t();
    o.kind = f.kind() <= static_cast<uint32_t>(FaultKind::kIntervention) ? static_cast<FaultKind>(f.kind())
                                                                      : FaultKind::kWrongStructure;
    for (uint32_t r : f.robots()) o.robots.push_back(static_cast<int>(r));
    o.detail = f.detail();
    faults_.push_back(std::move(o));
  }
  next_fault_ = std::max<uint64_t>(in.fault_count(), faults_.empty() ? 0 : faults_.back().index + 1);
  cascade_counts_ = {in.cascades_open(), in.cascades_done(), in.cascades_no_update(), in.cascades_superseded()};
  open_.clear();
  std::fill(cause_.begin(), cause_.end(), 0);
  prop_sim_.Restore(in.propagation_sim());
  prop_wall_.Restore(in.propagation_wall());
  hop_.Restore(in.bus_hop());
  ++version_;
}

}  // namespace flotilla::monitor
