#include "world/microscopic.h"

#include <span>

#include "agent/rng.h"
#include "world/micro_advance.h"
#include "world/micro_events.h"

namespace flotilla::world {

namespace {

// The step-by-step sampler: every encounter drawn and tried.
class Model {
 public:
  Model(const synth::Ruleset& rules, const synth::Target& target, const MicroOptions& o, uint64_t seed,
        uint64_t run)
      : rules_(rules), o_(o), state_(rules, target, o.modules, !o.reverse_updates_with_p_rev), rng_(seed, run) {}

  const SwarmState& state() const { return state_; }

  StatusOr<MicroAdvance> Advance(uint64_t /*budget*/) {
    auto changed = Step();
    if (!changed.ok()) return changed.status();
    return MicroAdvance{1, *changed};
  }

 private:
  // One encounter; returns whether anything changed.
  StatusOr<bool> Step() {
    switch (o_.mode) {
      case MicroMode::kPair: {
        const int n = state_.modules();
        const int x = static_cast<int>(rng_.Below(n));
        int y = static_cast<int>(rng_.Below(n - 1));
        if (y >= x) ++y;
        if (state_.component(x) != state_.component(y)) return TryLink(x, y);
        for (int s = 1; s <= state_.connectors(); ++s) {
          if (state_.partner(x, s) == y) return TryUnlink(x, s);
        }
        return false;
      }
      case MicroMode::kPwEdge: {
        bool changed = false;
        if (auto l = LinkAcross(); !l.ok()) return l; else changed = *l;
        const auto& bonds = state_.bonds();
        if (!bonds.empty()) {
          const auto b = bonds[rng_.Below(static_cast<uint32_t>(bonds.size()))];
          auto u = TryUnlink(b.m, b.s);
          if (!u.ok()) return u;
          changed |= *u;
        }
        return changed;
      }
      case MicroMode::kPwSweep: {
        bool changed = false;
        if (auto l = LinkAcross(); !l.ok()) return l; else changed = *l;
        const std::vector<Assemblies::BondRef> snapshot = state_.bonds();
        for (const auto& b : snapshot) {
          if (state_.partner(b.m, b.s) < 0) continue;  // gone with an earlier unlink's updates
          auto u = TryUnlink(b.m, b.s);
          if (!u.ok()) return u;
          changed |= *u;
        }
        return changed;
      }
    }
    return false;
  }

  // A uniform pair of modules in different components (PW(G)), if any.
  StatusOr<bool> LinkAcross() {
    if (state_.component_count() < 2) return false;
    const int n = state_.modules();
    for (;;) {
      const int x = static_cast<int>(rng_.Below(n));
      int y = static_cast<int>(rng_.Below(n - 1));
      if (y >= x) ++y;
      if (state_.component(x) != state_.component(y)) return TryLink(x, y);
    }
  }

  StatusOr<bool> TryLink(int x, int y) {
    if (state_.free_slots(x) == 0 || state_.free_slots(y) == 0) return false;
    const int cx = state_.FreeSlot(x, static_cast<int>(rng_.Below(state_.free_slots(x))));
    const int cy = state_.FreeSlot(y, static_cast<int>(rng_.Below(state_.free_slots(y))));
    const auto matches = rules_.Find(synth::RuleKind::kLink, state_.Rel(x, cx), state_.Rel(y, cy));
    if (matches.empty()) return false;
    const synth::Match m = matches[rng_.Below(static_cast<uint32_t>(matches.size()))];
    if (!rng_.Bernoulli(rules_.rule(m.rule).p.value_or(1.0))) return false;
    return state_.Link(x, cx, y, cy, m.rule, m.swapped);
  }

  // A reverse rule on the bond at (x, cx): an unlink, or (when reverse updates
  // are not instant) a reverse update, chosen uniformly, fired with p_rev.
  StatusOr<bool> TryUnlink(int x, int cx) {
    const int y = state_.partner(x, cx), cy = state_.partner_slot(x, cx);
    const synth::RelLabel rx = state_.Rel(x, cx), ry = state_.Rel(y, cy);
    const auto unlinks = rules_.Find(synth::RuleKind::kUnlink, rx, ry);
    std::span<const synth::Match> reverse;
    if (o_.reverse_updates_with_p_rev) {
      const auto updates = rules_.Find(synth::RuleKind::kUpdate, rx, ry);
      if (!updates.empty() && rules_.rule(updates[0].rule).reverse) reverse = updates;
    }
    const size_t total = unlinks.size() + reverse.size();
    if (total == 0) return false;
    const size_t pick = rng_.Below(static_cast<uint32_t>(total));
    const synth::Match m = pick < unlinks.size() ? unlinks[pick] : reverse[pick - unlinks.size()];
    if (!rng_.Bernoulli(rules_.rule(m.rule).p.value_or(o_.p_rev))) return false;
    const Status s = pick < unlinks.size() ? state_.Unlink(x, cx, m.rule, m.swapped)
                                           : state_.Update(x, cx, m.rule, m.swapped);
    if (!s.ok()) return s;
    return true;
  }

  const synth::Ruleset& rules_;
  const MicroOptions& o_;
  SwarmState state_;
  Rng rng_;
};

// A run with either sampler: yields sampled, the first target and the
// maximum yield noted, at the steps where they happen (the yield changes
// only at an encounter that changed something, the last of an advance).
template <class Sampler>
RunResult Run(Sampler& model, const synth::Target& target, const MicroOptions& o, const std::atomic<bool>* stop) {
  RunResult r;
  const int max_yield = o.modules / target.size();
  const uint64_t every = o.sample_every == 0 ? o.steps : o.sample_every;
  auto observe = [&](uint64_t step) {
    const int y = model.state().yield();
    if (y > 0 && r.first_target_step < 0) r.first_target_step = static_cast<int64_t>(step);
    if (y == max_yield && max_yield > 0 && r.max_yield_step < 0) {
      r.max_yield_step = static_cast<int64_t>(step);
      r.links_at_max_yield = static_cast<int64_t>(model.state().counters().links);
    }
  };
  r.yield.push_back(static_cast<uint16_t>(model.state().yield()));
  observe(0);
  uint64_t next_sample = every;
  for (uint64_t step = 0, turn = 0; step < o.steps; ++turn) {
    if (stop && (turn & 1023) == 1023 && stop->load(std::memory_order_relaxed)) {
      r.interrupted = true;
      break;
    }
    const uint16_t before = static_cast<uint16_t>(model.state().yield());
    auto advance = model.Advance(o.steps - step);
    if (!advance.ok()) {
      r.status = advance.status();
      break;
    }
    step += advance->steps;
    for (; next_sample <= step; next_sample += every) {
      r.yield.push_back(next_sample < step ? before : static_cast<uint16_t>(model.state().yield()));
    }
    r.null_steps += advance->steps - (advance->changed ? 1 : 0);
    r.steps = step;
    observe(step);
    if (o.stop_at_yield > 0 && model.state().yield() >= o.stop_at_yield) break;
  }
  r.counters = model.state().counters();
  r.final_yield = model.state().yield();
  return r;
}

}  // namespace

RunResult RunMicroscopic(const synth::Ruleset& rules, const synth::Target& target, const MicroOptions& o,
                         uint64_t seed, uint64_t run_index, const std::atomic<bool>* stop) {
  if (o.sampler == MicroSampler::kEvents) {
    MicroEventSampler model(rules, target, o, seed, run_index);
    return Run(model, target, o, stop);
  }
  Model model(rules, target, o, seed, run_index);
  return Run(model, target, o, stop);
}

}  // namespace flotilla::world
