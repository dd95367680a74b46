#include "world/agent_world.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <unordered_map>

#include "world/latch_table.h"
#include "world/run_recorder.h"
#include "world/tank.h"
#include "world/well_mixed.h"

namespace flotilla::world {

namespace {

struct Event {
  enum Type { kEncounter, kDeliver, kTimer, kLatchDeadline } type;
  double t;
  uint64_t seq;
  int robot = -1, slot = 0;
  uint64_t id = 0;  // timer id, or latch id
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
      : target_(target),
        o_(o),
        link_schedule_(o.link, o.interventions),
        rng_(seed, run),
        table_(target, o.modules),
        recorder_(rules, o.modules, o.record_history) {
    const Rng env_rng(seed ^ kEnvironmentSeed, run);
    if (o.world == WorldKind::kTank) {
      tank_ = std::make_unique<Tank>(o.tank.model, o.tank.flow, o.modules, env_rng, 0, o.tank.threads);
      env_ = tank_.get();
    } else {
      well_mixed_ = std::make_unique<WellMixed>(o.encounter_rate_hz, env_rng);
      env_ = well_mixed_.get();
    }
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
    r.run.yield.push_back(static_cast<uint16_t>(table_.assemblies().yield()));
    r.sample_time_s.push_back(0);
    Push(Make(Event::kEncounter, env_->next_time()));
    if (o_.trace) {
      for (int i = 0; i < o_.modules; ++i) Trace(i);
    }
    double next_tick = 0;
    while (!queue_.empty()) {
      Event e = queue_.top();
      queue_.pop();
      if (o_.time_limit_s > 0 && e.t > o_.time_limit_s) {
        now_ = o_.time_limit_s;
        break;
      }
      now_ = e.t;
      if (o_.trace && now_ >= next_tick) {
        Tick(encounters_);
        next_tick = now_ + std::max(1e-3, o_.trace->every_s());
      }
      if (!Dispatch(e, stop, r)) break;
      if (NoteYield(r)) break;
    }
    Finish(r);
    return r;
  }

 private:
  // One event; false when the run is over (steps spent, or stopped).
  bool Dispatch(const Event& e, const std::atomic<bool>* stop, AgentRunResult& r) {
    switch (e.type) {
      case Event::kEncounter: {
        if (encounters_ >= o_.steps) return false;
        if (stop && (encounters_ & 1023) == 0 && stop->load(std::memory_order_relaxed)) {
          r.run.interrupted = true;
          return false;
        }
        Encounter(r);
        return true;
      }
      case Event::kDeliver: {
        const LatchTable::Latch* L = table_.At(e.robot, e.slot);
        if (L && L->id == e.id) {
          Handle(e.robot, [&](agent::Controller& c, agent::Effects& out) { c.OnMessage(e.slot, e.msg, out); });
        }
        return true;
      }
      case Event::kTimer:
        Handle(e.robot, [&](agent::Controller& c, agent::Effects& out) { c.OnTimer(e.id, out); });
        return true;
      case Event::kLatchDeadline: {
        const LatchTable::Latch* L = table_.Find(e.id);
        if (L && !L->bonded) {
          ++timeout_releases_;
          ReleaseLatch(e.id, false);
        }
        return true;
      }
    }
    return true;
  }

  // The environment's next step: contacts opened where latches may, the
  // next encounter scheduled, the yield sampled.
  void Encounter(AgentRunResult& r) {
    touches_.clear();
    if (env_->Step(table_, touches_)) ++encounters_;
    if (touches_.empty()) ++r.run.null_steps;
    for (const Touch& t : touches_) {
      if (table_.CanOpen(t.a, t.sa, t.b, t.sb)) OpenContact(t);
    }
    Push(Make(Event::kEncounter, env_->next_time()));
    const uint64_t every = o_.sample_every == 0 ? o_.steps : o_.sample_every;
    if (encounters_ % every == 0) {
      r.run.yield.push_back(static_cast<uint16_t>(table_.assemblies().yield()));
      r.sample_time_s.push_back(now_);
    }
  }

  // The first target and the maximum yield, when they come; true when the
  // run stops at this yield.
  bool NoteYield(AgentRunResult& r) {
    const int max_yield = o_.modules / target_.size();
    const int y = table_.assemblies().yield();
    if (y > 0 && r.first_target_time_s < 0) {
      r.first_target_time_s = now_;
      r.run.first_target_step = static_cast<int64_t>(encounters_);
    }
    if (max_yield > 0 && y == max_yield && r.max_yield_time_s < 0) {
      r.max_yield_time_s = now_;
      r.run.max_yield_step = static_cast<int64_t>(encounters_);
      r.run.links_at_max_yield = static_cast<int64_t>(table_.links());
    }
    return o_.stop_at_yield > 0 && y >= o_.stop_at_yield;
  }

  // The run's counters, its faults and its history.
  void Finish(AgentRunResult& r) {
    const Assemblies& as = table_.assemblies();
    r.run.steps = encounters_;
    r.run.final_yield = as.yield();
    r.run.counters.links = table_.links();
    r.run.counters.unlinks = table_.unlinks();
    r.run.counters.wrong_structures = as.wrong_structures();
    r.run.counters.targets_broken = as.targets_broken();
    r.end_time_s = now_;
    AgentFaults& f = r.faults;
    f.wrong_structures = as.wrong_structures();
    f.timeout_releases = timeout_releases_;
    f.stale_firings = recorder_.stale_firings();
    f.bonds_lost = recorder_.bonds_lost();
    f.label_resets = recorder_.resets();
    f.messages = messages_;
    if (tank_) f.numerical_resets = tank_->stats().numerical_resets;
    for (const agent::Controller& c : robots_) {
      f.aborted += c.counters().aborted;
      f.timeout_releases += c.counters().timeout_releases;
      f.lost_latches += c.counters().lost_latches;
    }
    if (o_.trace) Tick(encounters_);
    r.history = recorder_.TakeHistory();
    r.history.end_time_s = now_;
  }

  // The emulated link of one latch, both directions.
  struct Link {
    agent::LinkDirection ab, ba;
  };
  static constexpr uint64_t kEnvironmentSeed = 0xE1C0'47E5'0000'0001ull;

  void Push(Event e) {
    e.seq = seq_++;
    queue_.push(std::move(e));
  }

  // A robot's state, for the trace.
  void Trace(int robot) {
    const agent::Controller& c = robots_[robot];
    TraceRobot t;
    t.robot = robot;
    t.label = c.label();
    t.peer.fill(-1);
    t.peer_slot.fill(0);
    for (int k = 1; k <= std::min(target_.connectors(), kTraceSlots); ++k) {
      const LatchTable::Latch* L = table_.At(robot, k);
      if (!L) continue;
      t.latched = static_cast<uint8_t>(t.latched | 1u << (k - 1));
      if (c.bonded(k)) t.bonded = static_cast<uint8_t>(t.bonded | 1u << (k - 1));
      const bool a = L->a == robot && L->sa == k;
      t.peer[k - 1] = a ? L->b : L->a;
      t.peer_slot[k - 1] = a ? L->sb : L->sa;
    }
    t.busy = c.busy();
    t.committed = static_cast<uint32_t>(c.counters().committed);
    t.aborted = static_cast<uint32_t>(c.counters().aborted);
    o_.trace->OnRobot(now_, t);
  }

  void Tick(uint64_t encounters) {
    TraceWorld w;
    const Assemblies& as = table_.assemblies();
    w.alive = o_.modules;
    w.yield = as.yield();
    w.max_yield = o_.modules / target_.size();
    w.encounters = encounters;
    w.contacts = table_.contacts();
    w.links = table_.links();
    w.unlinks = table_.unlinks();
    w.wrong_structures = as.wrong_structures();
    w.bonds_lost = recorder_.bonds_lost();
    w.timeout_releases = timeout_releases_;
    w.stale_firings = recorder_.stale_firings();
    w.label_resets = recorder_.resets();
    w.halves = recorder_.halves();
    poses_.clear();
    if (tank_) tank_->Poses(poses_);
    o_.trace->OnTick(now_, w, poses_);
  }

  // The world latches the two connectors and tells both robots.
  void OpenContact(const Touch& t) {
    const uint64_t id = table_.Open(t.a, t.sa, t.b, t.sb);
    env_->OnOpened(*table_.Find(id));
    links_.emplace(id, Link{});
    Push(Make(Event::kLatchDeadline, now_ + o_.latch_timeout_s, t.a, t.sa, id));
    Handle(t.a, [&](agent::Controller& c, agent::Effects& out) { c.OnContact(t.sa, static_cast<uint32_t>(t.b), t.sb, out); });
    // The first robot may have refused it (the locked protocol): then the
    // other never hears of it.
    if (!table_.Find(id)) return;
    Handle(t.b, [&](agent::Controller& c, agent::Effects& out) { c.OnContact(t.sb, static_cast<uint32_t>(t.a), t.sa, out); });
  }

  // Releases a latch (messages in flight die with it) and tells both robots.
  // A bond released by its unlink rule's participant is an unlink; any other
  // release of a bond is a loss.
  void ReleaseLatch(uint64_t id, bool unlink) {
    auto L = table_.Release(id);
    if (!L) return;
    env_->OnReleased(*L);
    links_.erase(id);
    if (L->bonded && !unlink) {
      recorder_.OnBondLost(now_, L->a, L->sa, L->b, L->sb);
      if (o_.trace) o_.trace->OnBondLost(now_, L->a, L->sa, L->b, L->sb);
    }
    Handle(L->a, [&](agent::Controller& c, agent::Effects& out) { c.OnReleased(L->sa, out); });
    Handle(L->b, [&](agent::Controller& c, agent::Effects& out) { c.OnReleased(L->sb, out); });
  }

  template <typename F>
  void Handle(int robot, F&& f) {
    agent::Effects out;
    f(robots_[robot], out);
    for (const auto& ap : out.applied) {
      const LatchTable::Latch* L = table_.At(robot, ap.slot);
      const int peer = L ? (L->a == robot ? L->b : L->a) : -1;
      recorder_.OnApplied(robot, peer, ap, now_, table_.assemblies());
      if (o_.trace) o_.trace->OnApplied(now_, robot, peer, ap);
    }
    if (!out.resets.empty()) {
      recorder_.OnReset(now_, robot);
      if (o_.trace) o_.trace->OnReset(now_, robot, out.resets.front().before);
    }
    for (const auto& s : out.sends) {
      const LatchTable::Latch* L = table_.At(robot, s.slot);
      if (!L) continue;  // no latch: the message goes nowhere
      const bool from_a = L->a == robot && L->sa == s.slot;
      ++messages_;
      Link& link = links_.at(L->id);
      const int peer = from_a ? L->b : L->a;
      const agent::LinkOptions& o = link_schedule_.At(now_, static_cast<uint32_t>(robot), static_cast<uint32_t>(peer));
      for (double t : (from_a ? link.ab : link.ba).Send(now_, o, rng_)) {
        Push(Make(Event::kDeliver, t, from_a ? L->b : L->a, from_a ? L->sb : L->sa, L->id, s.msg));
      }
    }
    for (const auto& t : out.timers) Push(Make(Event::kTimer, now_ + t.delay_s, robot, 0, t.id));
    const bool unlink_done = std::any_of(out.applied.begin(), out.applied.end(), [](const auto& ap) {
      return ap.kind == agent::TxnKind::kUnlink && !ap.coordinator;
    });
    for (const auto& d : out.latches) {
      const LatchTable::Latch* L = table_.At(robot, d.slot);
      if (!L) continue;
      if (!d.keep) {
        ReleaseLatch(L->id, unlink_done);
      } else {
        const uint64_t id = L->id;
        const LatchTable::KeepResult k = table_.Keep(robot, d.slot, id);
        if (k == LatchTable::KeepResult::kCannotBond) ReleaseLatch(id, false);
        if (k == LatchTable::KeepResult::kBonded) env_->OnBonded(*table_.Find(id));
      }
    }
    if (o_.trace) Trace(robot);
  }

  const synth::Target& target_;
  const AgentOptions& o_;
  agent::ControllerOptions robot_options_;
  const agent::LinkSchedule link_schedule_;
  Rng rng_;  // the links
  std::unique_ptr<WellMixed> well_mixed_;
  std::unique_ptr<Tank> tank_;
  Environment* env_ = nullptr;  // one of the two
  LatchTable table_;
  RunRecorder recorder_;
  std::vector<agent::Controller> robots_;
  std::unordered_map<uint64_t, Link> links_;
  std::priority_queue<Event, std::vector<Event>, std::greater<Event>> queue_;
  uint64_t seq_ = 0;
  double now_ = 0;
  uint64_t encounters_ = 0;
  std::vector<Touch> touches_;  // reused from step to step
  uint64_t timeout_releases_ = 0, messages_ = 0;
  std::vector<Pose> poses_;  // for the trace
};

}  // namespace

AgentRunResult RunAgents(const synth::Ruleset& rules, const synth::Target& target, const AgentOptions& options,
                         uint64_t seed, uint64_t run_index, const std::atomic<bool>* stop) {
  return World(rules, target, options, seed, run_index).Run(stop);
}

}  // namespace flotilla::world
