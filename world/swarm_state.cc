#include "world/swarm_state.h"

namespace flotilla::world {

namespace {
constexpr int kClosureLimit = 100000;
}  // namespace

SwarmState::SwarmState(const synth::Ruleset& rules, const synth::Target& target, int modules,
                       bool instant_reverse_updates)
    : rules_(rules), instant_reverse_(instant_reverse_updates), a_(target, modules), label_(modules) {}

Status SwarmState::Update(int x, int cx, uint32_t rule, bool swapped) {
  const synth::Rule& r = rules_.rule(rule);
  const int y = a_.partner(x, cx), cy = a_.partner_slot(x, cx);
  Write(x, cx, r.rhs[swapped ? 1 : 0]);
  Write(y, cy, r.rhs[swapped ? 0 : 1]);
  ++counters_.updates;
  return Closure({x, y});
}

SwarmCounters SwarmState::counters() const {
  SwarmCounters c = counters_;
  c.wrong_structures = a_.wrong_structures();
  c.targets_broken = a_.targets_broken();
  return c;
}

StatusOr<bool> SwarmState::Link(int x, int cx, int y, int cy, uint32_t rule, bool swapped) {
  if (!a_.Bond(x, cx, y, cy)) {
    ++counters_.geometry_rejects;
    return false;
  }
  const synth::Rule& r = rules_.rule(rule);
  Write(x, cx, r.rhs[swapped ? 1 : 0]);
  Write(y, cy, r.rhs[swapped ? 0 : 1]);
  ++counters_.links;
  if (Status st = Closure({x, y}); !st.ok()) return st;
  return true;
}

Status SwarmState::Unlink(int x, int cx, uint32_t rule, bool swapped) {
  const synth::Rule& r = rules_.rule(rule);
  const int y = a_.partner(x, cx), cy = a_.partner_slot(x, cx);
  a_.Unbond(x, cx);
  Write(x, cx, r.rhs[swapped ? 1 : 0]);
  Write(y, cy, r.rhs[swapped ? 0 : 1]);
  ++counters_.unlinks;
  return Closure({x, y});
}

Status SwarmState::Closure(std::vector<int> work) {
  const int n = a_.connectors();
  int applied = 0;
  while (!work.empty()) {
    const int m = work.back();
    work.pop_back();
    for (int s = 1; s <= n; ++s) {
      const int p = a_.partner(m, s);
      if (p < 0) continue;
      const int ps = a_.partner_slot(m, s);
      const auto matches = rules_.Find(synth::RuleKind::kUpdate, Rel(m, s), Rel(p, ps));
      if (matches.empty() || (!instant_reverse_ && rules_.rule(matches[0].rule).reverse)) continue;
      for (const synth::Match& mt : matches) {
        if (mt.rule != matches[0].rule) {
          return Status::InvalidArgument("two update rules match one bond: " +
                                         synth::ToString(rules_.rule(matches[0].rule), n) + " and " +
                                         synth::ToString(rules_.rule(mt.rule), n));
        }
      }
      // A symmetric left side matches both ways; the first is taken, so that
      // updates stay deterministic.
      const synth::Rule& r = rules_.rule(matches[0].rule);
      Write(m, s, r.rhs[matches[0].swapped ? 1 : 0]);
      Write(p, ps, r.rhs[matches[0].swapped ? 0 : 1]);
      ++counters_.updates;
      if (++applied > kClosureLimit) {
        return Status::InvalidArgument("update rules never come to rest (more than 100000 in one closure)");
      }
      work.push_back(m);
      work.push_back(p);
      break;  // m's labels changed: rescan it from its first slot
    }
  }
  return Status::Ok();
}

}  // namespace flotilla::world
