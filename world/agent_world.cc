#include "world/agent_world.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <unordered_map>

#include "world/assemblies.h"

namespace flotilla::world {

namespace {

struct Event {
  enum Type { kEncounter, kDeliver, kTimer, kLatchDeadline } type;
  double t;
  uint64_t seq;
  int robot = -1, slot = 0;
  uint64_t id = 0;  // timer id, or latch generation
  agent::Message msg;
  bool operator>(const Event& o) const { return t != o.t ? t > o.t : seq > o.seq; }
};

Event Make(Event::Type type, double t, int robot = -1, int slot = 0, uint64_t id = 0, const agent::Message& msg = {}) {
  Event e{};
  e.type = type;
  e.t = t;
  e.robot = robot;
  e.slot = slot;
  e.id = id;
  e.msg = msg;
  return e;
}

class World {
 public:
  World(const synth::Ruleset& rules, const synth::Target& target, const AgentOptions& o, uint64_t seed, uint64_t run)
      : rules_(rules), target_(target), o_(o), n_(target.connectors()), rng_(seed, run), a_(target, o.modules),
        latch_at_(static_cast<size_t>(o.modules) * (n_ + 1), -1), reserved_(o.modules, 0) {
    agent::ControllerOptions co = o.controller;
    const double pairs = 0.5 * o.modules * (o.modules - 1);
    co.unlink_rate_hz = o.unlink_rate_hz.value_or(o.encounter_rate_hz / pairs);
    robot_options_ = co;
    for (int i = 0; i < o.modules; ++i) {
      robots_.emplace_back(static_cast<uint32_t>(i), rules, robot_options_, seed ^ (run * 0x9E3779B97F4A7C15ull));
    }
  }

  AgentRunResult Run(const std::atomic<bool>* stop) {
    AgentRunResult r;
    const int max_yield = o_.modules / target_.size();
    const uint64_t every = o_.sample_every == 0 ? o_.steps : o_.sample_every;
    r.run.yield.push_back(static_cast<uint16_t>(a_.yield()));
    r.sample_time_s.push_back(0);
    Push(Make(Event::kEncounter, NextEncounter(0)));
    uint64_t encounters = 0;
    while (!queue_.empty()) {
      Event e = queue_.top();
      queue_.pop();
      now_ = e.t;
      if (e.type == Event::kEncounter) {
        if (encounters >= o_.steps) break;
        if (stop && (encounters & 1023) == 0 && stop->load(std::memory_order_relaxed)) {
          r.run.interrupted = true;
          break;
        }
        ++encounters;
        if (!Encounter()) ++r.run.null_steps;
        Push(Make(Event::kEncounter, NextEncounter(now_)));
        if (encounters % every == 0) {
          r.run.yield.push_back(static_cast<uint16_t>(a_.yield()));
          r.sample_time_s.push_back(now_);
        }
      } else if (e.type == Event::kDeliver) {
        const int l = latch_at_[Port(e.robot, e.slot)];
        if (l >= 0 && latches_[l].gen == e.id) Handle(e.robot, [&](agent::Controller& c, agent::Effects& out) {
            c.OnMessage(e.slot, e.msg, out);
          });
      } else if (e.type == Event::kTimer) {
        Handle(e.robot, [&](agent::Controller& c, agent::Effects& out) { c.OnTimer(e.id, out); });
      } else if (e.type == Event::kLatchDeadline) {
        const int l = latch_at_[Port(e.robot, e.slot)];
        if (l >= 0 && latches_[l].gen == e.id && !latches_[l].bonded) {
          ++faults_.timeout_releases;
          ReleaseLatch(l);
        }
      }
      const int y = a_.yield();
      if (y > 0 && r.first_target_time_s < 0) {
        r.first_target_time_s = now_;
        r.run.first_target_step = static_cast<int64_t>(encounters);
      }
      if (max_yield > 0 && y == max_yield && r.max_yield_time_s < 0) {
        r.max_yield_time_s = now_;
        r.run.max_yield_step = static_cast<int64_t>(encounters);
        r.run.links_at_max_yield = static_cast<int64_t>(links_);
      }
      if (o_.stop_at_yield > 0 && y >= o_.stop_at_yield) break;
    }
    r.run.steps = encounters;
    r.run.final_yield = a_.yield();
    r.run.counters.links = links_;
    r.run.counters.unlinks = unlinks_;
    r.run.counters.wrong_structures = a_.wrong_structures();
    r.run.counters.targets_broken = a_.targets_broken();
    r.end_time_s = now_;
    faults_.wrong_structures = a_.wrong_structures();
    for (const agent::Controller& c : robots_) {
      faults_.aborted += c.counters().aborted;
      faults_.timeout_releases += c.counters().timeout_releases;
      faults_.lost_latches += c.counters().lost_latches;
    }
    r.faults = faults_;
    r.history.modules = o_.modules;
    r.history.applications = std::move(history_);
    r.history.losses = std::move(history_losses_);
    return r;
  }

 private:
  struct Latch {
    int a, sa, b, sb;
    uint64_t gen;
    bool keep_a = false, keep_b = false, bonded = false;
    agent::LinkDirection ab, ba;
    std::vector<int> reserved;  // robots whose components wait on this contact
  };

  size_t Port(int robot, int slot) const { return static_cast<size_t>(robot) * (n_ + 1) + slot; }
  void Push(Event e) {
    e.seq = seq_++;
    queue_.push(std::move(e));
  }
  double NextEncounter(double t) { return t - std::log(1.0 - rng_.Uniform()) / o_.encounter_rate_hz; }

  // Pair mode: a uniform pair; across sub-assemblies, on free connectors,
  // where the geometry allows and neither sub-assembly awaits another
  // contact, the world latches them and tells both robots.
  bool Encounter() {
    const int n = o_.modules;
    const int x = static_cast<int>(rng_.Below(n));
    int y = static_cast<int>(rng_.Below(n - 1));
    if (y >= x) ++y;
    if (a_.component(x) == a_.component(y) || reserved_[x] || reserved_[y]) return false;
    if (a_.free_slots(x) == 0 || a_.free_slots(y) == 0) return false;
    const int cx = a_.FreeSlot(x, static_cast<int>(rng_.Below(a_.free_slots(x))));
    const int cy = a_.FreeSlot(y, static_cast<int>(rng_.Below(a_.free_slots(y))));
    if (!a_.Fits(x, cx, y, cy)) return false;
    const int l = static_cast<int>(latches_.size());
    latches_.push_back({x, cx, y, cy, ++gen_, false, false, false, agent::LinkDirection(&o_.link),
                        agent::LinkDirection(&o_.link), {}});
    for (int m : a_.members(a_.component(x))) latches_[l].reserved.push_back(m);
    for (int m : a_.members(a_.component(y))) latches_[l].reserved.push_back(m);
    for (int m : latches_[l].reserved) reserved_[m] = 1;
    latch_at_[Port(x, cx)] = latch_at_[Port(y, cy)] = l;
    Push(Make(Event::kLatchDeadline, now_ + o_.latch_timeout_s, x, cx, gen_));
    Handle(x, [&](agent::Controller& c, agent::Effects& out) { c.OnContact(cx, static_cast<uint32_t>(y), cy, out); });
    Handle(y, [&](agent::Controller& c, agent::Effects& out) { c.OnContact(cy, static_cast<uint32_t>(x), cx, out); });
    return true;
  }

  void Unreserve(Latch& L) {
    for (int m : L.reserved) reserved_[m] = 0;
    L.reserved.clear();
  }

  void ReleaseLatch(int l) {
    Latch& L = latches_[l];
    if (L.bonded) {
      a_.Unbond(L.a, L.sa);
      ++unlinks_;
      // An unlink rule's bond is released by its participant once both halves
      // are applied; any other release of a bond is a loss.
      if (!unlinking_) {
        ++faults_.bonds_lost;
        if (o_.record_history) history_losses_.push_back({now_, L.a, L.sa, L.b, L.sb});
      }
    }
    Unreserve(L);
    latch_at_[Port(L.a, L.sa)] = latch_at_[Port(L.b, L.sb)] = -1;
    L.gen = 0;  // messages in flight die with the latch
    const int a = L.a, sa = L.sa, b = L.b, sb = L.sb;
    Handle(a, [&](agent::Controller& c, agent::Effects& out) { c.OnReleased(sa, out); });
    Handle(b, [&](agent::Controller& c, agent::Effects& out) { c.OnReleased(sb, out); });
  }

  void Keep(int robot, int slot) {
    const int l = latch_at_[Port(robot, slot)];
    if (l < 0) return;
    Latch& L = latches_[l];
    (robot == L.a ? L.keep_a : L.keep_b) = true;
    if (!L.keep_a || !L.keep_b || L.bonded) return;
    if (!a_.Bond(L.a, L.sa, L.b, L.sb)) {  // cannot happen: reserved sub-assemblies only shrink
      ReleaseLatch(l);
      return;
    }
    L.bonded = true;
    ++links_;
    Unreserve(L);
  }

  // Is some update rule due in the sub-assembly of `m` (with m holding `as`)?
  bool UpdateDue(int m, synth::Label as) const {
    for (int v : a_.members(a_.component(m))) {
      for (int s = 1; s <= n_; ++s) {
        const int p = a_.partner(v, s);
        if (p < v) continue;
        const synth::Label lv = v == m ? as : robots_[v].label(), lp = p == m ? as : robots_[p].label();
        if (!rules_.Find(synth::RuleKind::kUpdate, synth::Rel(lv, s, n_), synth::Rel(lp, a_.partner_slot(v, s), n_))
                 .empty()) {
          return true;
        }
      }
    }
    return false;
  }

  // A history entry holding one robot's half.
  Application FirstHalf(int robot, const agent::Effects::Applied& ap) const {
    Application a;
    a.txn = ap.txn;
    a.kind = static_cast<AppKind>(ap.kind);
    a.rule = ap.rule;
    a.swapped = ap.swapped;
    a.robot_c = robot;
    a.slot_c = ap.slot;
    a.before_c = ap.before;
    a.after_c = ap.after;
    a.t_c = now_;
    return a;
  }

  void Record(int robot, const agent::Effects::Applied& ap) {
    if (ap.coordinator) {
      if (ap.kind == agent::TxnKind::kLink) {
        const int l = latch_at_[Port(robot, ap.slot)];
        const int peer = l < 0 ? -1 : (latches_[l].a == robot ? latches_[l].b : latches_[l].a);
        if (UpdateDue(robot, ap.before) || (peer >= 0 && UpdateDue(peer, robots_[peer].label()))) {
          ++faults_.stale_firings;
        }
      }
      if (!o_.record_history) return;
      txn_index_[ap.txn] = history_.size();
      history_.push_back(FirstHalf(robot, ap));
    } else if (o_.record_history) {
      auto it = txn_index_.find(ap.txn);
      if (it == txn_index_.end()) {  // a participant half with no coordinator half
        history_.push_back(FirstHalf(robot, ap));
        return;
      }
      Application& a = history_[it->second];
      a.robot_p = robot;
      a.slot_p = ap.slot;
      a.before_p = ap.before;
      a.after_p = ap.after;
      a.t_p = now_;
      txn_index_.erase(it);
    }
  }

  template <typename F>
  void Handle(int robot, F&& f) {
    agent::Effects out;
    f(robots_[robot], out);
    for (const auto& ap : out.applied) Record(robot, ap);
    for (const auto& s : out.sends) {
      const int l = latch_at_[Port(robot, s.slot)];
      if (l < 0) continue;  // no latch: the message goes nowhere
      Latch& L = latches_[l];
      const bool from_a = L.a == robot && L.sa == s.slot;
      ++faults_.messages;
      for (double t : (from_a ? L.ab : L.ba).Send(now_, rng_)) {
        Push(Make(Event::kDeliver, t, from_a ? L.b : L.a, from_a ? L.sb : L.sa, L.gen, s.msg));
      }
    }
    for (const auto& t : out.timers) Push(Make(Event::kTimer, now_ + t.delay_s, robot, 0, t.id));
    const bool unlink_done = std::any_of(out.applied.begin(), out.applied.end(), [](const auto& ap) {
      return ap.kind == agent::TxnKind::kUnlink && !ap.coordinator;
    });
    for (const auto& d : out.latches) {
      if (d.keep) {
        Keep(robot, d.slot);
      } else if (const int l = latch_at_[Port(robot, d.slot)]; l >= 0) {
        unlinking_ = unlink_done;
        ReleaseLatch(l);
        unlinking_ = false;
      }
    }
  }

  const synth::Ruleset& rules_;
  const synth::Target& target_;
  const AgentOptions& o_;
  const int n_;
  agent::ControllerOptions robot_options_;
  Rng rng_;
  Assemblies a_;
  std::vector<agent::Controller> robots_;
  std::vector<Latch> latches_;
  std::vector<int> latch_at_;
  std::vector<char> reserved_;
  std::priority_queue<Event, std::vector<Event>, std::greater<Event>> queue_;
  uint64_t seq_ = 0, gen_ = 0;
  double now_ = 0;
  uint64_t links_ = 0, unlinks_ = 0;
  AgentFaults faults_;
  std::vector<Application> history_;
  std::vector<BondLoss> history_losses_;
  bool unlinking_ = false;  // set while a participant's unlink half releases its latch
  std::unordered_map<uint64_t, size_t> txn_index_;
};

}  // namespace

AgentRunResult RunAgents(const synth::Ruleset& rules, const synth::Target& target, const AgentOptions& options,
                         uint64_t seed, uint64_t run_index, const std::atomic<bool>* stop) {
  return World(rules, target, options, seed, run_index).Run(stop);
}

}  // namespace flotilla::world
