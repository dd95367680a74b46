// GS (Stage I alone) and Singleton (GS with S_max >= |V|) as rulesets.
#include "synth/gs.h"
#include "synth/synthesis.h"
#include "synth/target_state.h"

namespace flotilla::synth {

namespace {

// Levels of the GS plan: an event happens one step after the latest event
// that produced either endpoint's label.
std::vector<PlannedEvent> PlanLevels(const Target& t, const GsResult& gs) {
  std::vector<int> vertex_level(t.size(), 0);
  std::vector<PlannedEvent> plan;
  for (const PlanEvent& ev : gs.plan) {
    const int level = 1 + std::max(vertex_level[ev.k], vertex_level[ev.v]);
    vertex_level[ev.k] = vertex_level[ev.v] = level;
    plan.push_back({ev.edge, level, false, 0});
  }
  return plan;
}

// Records the trace of a plan of pure link events (no updates).
void RecordTrace(const Target& t, const GsResult& gs, const std::vector<int>& own_unlink,
                 Synthesis& s) {
  TargetState state(t);
  for (size_t i = 0; i < gs.plan.size(); ++i) {
    const PlanEvent& ev = gs.plan[i];
    state.Apply(gs.links[i], ev.edge, ev.k, false);
    TraceEvent te;
    te.edge = ev.edge;
    te.final = i + 1 == gs.plan.size();
    te.own_unlink = own_unlink.empty() ? -1 : own_unlink[i];
    te.vertices = state.Component(ev.k);
    te.labels = state.label;
    te.present = state.present;
    s.trace.push_back(std::move(te));
  }
}

Synthesis FromGs(const Target& t, const SynthOptions& o, const GsResult& gs, bool with_unlinks) {
  Synthesis s;
  s.options = o;
  std::vector<Rule> rules;
  std::vector<int> own_unlink;
  // The rel labels each rule read, for the unlink's right side.
  for (size_t i = 0; i < gs.links.size(); ++i) {
    rules.push_back(gs.links[i]);
    if (with_unlinks && i + 1 < gs.links.size()) {
      const Rule& l = gs.links[i];
      own_unlink.push_back(static_cast<int>(rules.size()));
      rules.push_back({RuleKind::kUnlink, {l.rhs[0], l.rhs[1]}, {l.lhs[0], l.lhs[1]}, false, {}});
    } else {
      own_unlink.push_back(-1);
    }
  }
  s.ruleset = Ruleset(t.connectors(), std::move(rules));
  s.final_labels = gs.final_labels;
  s.plan = PlanLevels(t, gs);
  if (!s.plan.empty()) {
    s.plan.back().final = true;
    for (const PlannedEvent& e : s.plan) s.schedule_steps = std::max(s.schedule_steps, e.level);
  }
  if (o.record_trace) RecordTrace(t, gs, with_unlinks ? own_unlink : std::vector<int>{}, s);
  return s;
}

}  // namespace

Synthesis SynthesizeGs(const Target& t, const SynthOptions& o) {
  return FromGs(t, o, GrowSubtrees(t, o.root, o.smax), /*with_unlinks=*/false);
}

Synthesis SynthesizeSingleton(const Target& t, const SynthOptions& o) {
  // One growing assembly: every neighbour is recruited, depth first.
  return FromGs(t, o, GrowSubtrees(t, o.root, t.size()), /*with_unlinks=*/true);
}

}  // namespace flotilla::synth
