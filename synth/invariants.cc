#include "synth/invariants.h"

#include <set>

#include "synth/analysis.h"

namespace flotilla::synth {

namespace {

// (edge, rule) pairs of `kind` that match a present bond among `vertices`.
std::set<std::pair<int, int>> Applicable(const Target& t, const Ruleset& rs, RuleKind kind,
                                         const std::vector<Label>& labels,
                                         const std::vector<char>& present,
                                         const std::vector<int>& vertices) {
  std::set<std::pair<int, int>> out;
  const int n = t.connectors();
  for (int v : vertices) {
    for (const Neighbor& nb : t.neighbors(v)) {
      if (!present[nb.edge] || nb.v < v) continue;
      for (const Match& m : rs.Find(kind, Rel(labels[v], nb.slot, n), Rel(labels[nb.v], nb.v_slot, n))) {
        out.insert({nb.edge, static_cast<int>(m.rule)});
      }
    }
  }
  return out;
}

std::string EdgeName(const Target& t, int e) {
  return std::to_string(t.edges()[e].a) + "-" + std::to_string(t.edges()[e].b);
}

}  // namespace

std::vector<std::string> CheckInvariants(const Target& t, const Synthesis& s) {
  std::vector<std::string> bad;
  const Ruleset& rs = s.ruleset;
  const int n = t.connectors();

  for (size_t i = 0; i < s.trace.size(); ++i) {  // I1
    const TraceEvent& ev = s.trace[i];
    const auto found = Applicable(t, rs, RuleKind::kUnlink, ev.labels, ev.present, ev.vertices);
    std::set<std::pair<int, int>> expected;
    if (ev.own_unlink >= 0) expected.insert({ev.edge, ev.own_unlink});
    if (found != expected) {
      std::string what;
      for (auto [e, r] : found) what += " [" + ToString(rs.rule(r), n) + " on " + EdgeName(t, e) + "]";
      bad.push_back("I1: after event " + std::to_string(i) + " on bond " + EdgeName(t, ev.edge) +
                    " the applicable unlinks are" + (what.empty() ? " none" : what) +
                    (ev.own_unlink >= 0 ? ", expected only its own" : ", expected none"));
    }
  }

  std::vector<int> all(t.size());
  for (int v = 0; v < t.size(); ++v) all[v] = v;
  const std::vector<char> full(t.edges().size(), 1);
  for (auto [e, r] : Applicable(t, rs, RuleKind::kUnlink, s.final_labels, full, all)) {  // I2
    bad.push_back("I2: unlink " + ToString(rs.rule(r), n) + " applies to bond " + EdgeName(t, e) +
                  " of the finished target");
  }
  std::set<RelLabel> link_lhs;  // I3
  for (const Rule& r : rs.rules()) {
    if (r.kind != RuleKind::kLink) continue;
    link_lhs.insert(r.lhs[0]);
    link_lhs.insert(r.lhs[1]);
  }
  for (int v = 0; v < t.size(); ++v) {
    std::set<int> used;
    for (const Neighbor& nb : t.neighbors(v)) used.insert(nb.slot);
    const int slots = n == 0 ? 1 : n;
    for (int c = 1; c <= slots; ++c) {
      if (n != 0 && used.count(c)) continue;
      const RelLabel l = Rel(s.final_labels[v], c, n);
      if (link_lhs.count(l)) {
        bad.push_back("I3: free slot " + std::to_string(c) + " of module " + std::to_string(v) +
                      " shows " + ToString(l, n) + ", the left side of a link rule");
      }
    }
  }
  for (auto [e, r] : Applicable(t, rs, RuleKind::kUpdate, s.final_labels, full, all)) {  // I4
    bad.push_back("I4: update " + ToString(rs.rule(r), n) + " applies to bond " + EdgeName(t, e) +
                  " of the finished target");
  }
  std::set<std::pair<RelLabel, RelLabel>> update_lhs;  // I5
  for (const Rule& r : rs.rules()) {
    if (r.kind != RuleKind::kUpdate) continue;
    if (!update_lhs.insert(std::minmax(r.lhs[0], r.lhs[1])).second) {
      bad.push_back("I5: two update rules share the left side of " + ToString(r, n));
    }
  }
  if (s.options.algorithm == Algorithm::kRgs && CountRules(rs).links > static_cast<int>(t.edges().size())) {
    bad.push_back("I6: " + std::to_string(CountRules(rs).links) + " link rules, more than the " +
                  std::to_string(t.edges().size()) + " of GS");
  }
  const int depth = LabelDepthSteps(rs, s.final_labels);  // I7
  if (depth != s.schedule_steps) {
    bad.push_back("I7: label depth gives " + std::to_string(depth) + " concurrent steps, the schedule " +
                  std::to_string(s.schedule_steps));
  }
  return bad;
}

}  // namespace flotilla::synth
