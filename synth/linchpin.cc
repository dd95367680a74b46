// Linchpin and extended Linchpin (docs/grammar.md §2.7): every piece is labelled
// distinctly and joined by the balanced schedule; no update rules.
#include "synth/gs.h"
#include "synth/schedule.h"
#include "synth/synthesis.h"
#include "synth/target_state.h"

namespace flotilla::synth {

Synthesis SynthesizeLinchpin(const Target& t, const SynthOptions& o) {
  const int n = t.connectors();
  // GS with S_max = 1 gives singleton blocks and the pre-order of edges.
  const GsResult gs = GrowSubtrees(t, o.root, 1);
  const std::vector<ScheduledJoin> joins =
      ScheduleJoins(t, gs, std::vector<int>(gs.blocks.size(), 0), JoinOrientation::kSize);

  Synthesis s;
  s.options = o;
  TargetState state(t);
  std::vector<Rule> rules;
  uint32_t l = 0;
  for (const ScheduledJoin& j : joins) {
    const RelLabel lx = state.RelAt(j.first, j.edge), ly = state.RelAt(j.second, j.edge);
    const uint32_t a = l + 1, b = l + 2;
    l += 2;
    const Rule link{RuleKind::kLink, {lx, ly}, {Fresh(a, n), Fresh(b, n)}, false, {}};
    rules.push_back(link);
    state.Apply(link, j.edge, j.first, false);
    int own = -1;
    if (!j.final) {  // the unlink restores l_n by write-back
      own = static_cast<int>(rules.size());
      rules.push_back({RuleKind::kUnlink, {Fresh(a, n), Fresh(b, n)}, {lx, ly}, false, {}});
    }
    s.plan.push_back({j.edge, j.level, j.final, 0});
    s.schedule_steps = std::max(s.schedule_steps, j.level);
    if (o.record_trace) {
      s.trace.push_back({j.edge, j.final, own, state.Component(j.first), state.label, state.present});
    }
  }
  s.ruleset = Ruleset(n, std::move(rules));
  s.final_labels = state.label;
  return s;
}

}  // namespace flotilla::synth
