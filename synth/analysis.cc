#include "synth/analysis.h"

#include <algorithm>
#include <unordered_map>

namespace flotilla::synth {

int LabelDepthSteps(const Ruleset& rs, const std::vector<Label>& final_labels) {
  std::unordered_map<uint32_t, int> depth{{0, 0}};
  for (bool changed = true; changed;) {
    changed = false;
    for (const Rule& r : rs.rules()) {
      if (r.is_reverse()) continue;
      auto d0 = depth.find(r.lhs[0].a), d1 = depth.find(r.lhs[1].a);
      if (d0 == depth.end() || d1 == depth.end()) continue;
      const int d = std::max(d0->second, d1->second) + (r.kind == RuleKind::kLink ? 1 : 0);
      for (const RelLabel& out : r.rhs) {
        auto [it, fresh] = depth.emplace(out.a, d);
        if (fresh) {
          changed = true;
        } else if (d < it->second) {
          it->second = d;
          changed = true;
        }
      }
    }
  }
  int steps = 0;
  for (const Label& l : final_labels) {
    auto it = depth.find(l.a);
    if (it == depth.end()) return -1;
    steps = std::max(steps, it->second);
  }
  return steps;
}

Analysis Analyze(const Synthesis& s, const Target& t) {
  Analysis a;
  a.counts = CountRules(s.ruleset);
  a.schedule_steps = s.schedule_steps;
  a.label_depth_steps = LabelDepthSteps(s.ruleset, s.final_labels);
  for (const PlannedEvent& e : s.plan) a.propagation_depth = std::max(a.propagation_depth, e.propagation_depth);
  a.target_size = t.size();
  return a;
}

}  // namespace flotilla::synth
