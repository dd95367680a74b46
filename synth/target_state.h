// Labels and bonds of a target's vertices during synthesis ("graph B"): which
// target edges are bonded and what each vertex holds. Internal to synth/.
#pragma once

#include <vector>

#include "synth/label.h"
#include "synth/rule.h"
#include "synth/target.h"

namespace flotilla::synth {

struct TargetState {
  explicit TargetState(const Target& target)
      : t(&target), label(target.size()), present(target.edges().size(), 0) {}

  RelLabel RelAt(int v, int e) const { return Rel(label[v], t->SlotOf(v, e), t->connectors()); }
  void Write(int v, int e, RelLabel g) { label[v] = WriteBack(g, t->SlotOf(v, e), t->connectors()); }
  // Applies rule r on edge e with x receiving rhs[swapped ? 1 : 0].
  void Apply(const Rule& r, int e, int x, bool swapped) {
    const int y = t->Other(x, e);
    Write(x, e, r.rhs[swapped ? 1 : 0]);
    Write(y, e, r.rhs[swapped ? 0 : 1]);
    if (r.kind == RuleKind::kLink) present[e] = 1;
    if (r.kind == RuleKind::kUnlink) present[e] = 0;
  }
  // Vertices connected to v by present edges, v first.
  std::vector<int> Component(int v) const;

  const Target* t;
  std::vector<Label> label;
  std::vector<char> present;
};

}  // namespace flotilla::synth
