#include "deploy/report/synth_report.h"

#include <cstdio>

namespace flotilla::deploy {

namespace {

using synth::Rule;
using synth::RuleKind;

const char* KindName(const Rule& r) {
  if (r.kind == RuleKind::kLink) return "link";
  if (r.kind == RuleKind::kUnlink) return "unlink";
  return r.reverse ? "reverse-update" : "update";
}

std::string LabelText(synth::Label l, int n) {
  if (n == 0) return std::to_string(l.a);
  return "(" + std::to_string(l.a) + "," + std::to_string(l.n) + ")";
}

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f s", s);
  return buf;
}

// --verify's findings, as `flotilla synth` prints them.
std::string VerifyText(const synth::VerifyReport& v, double seconds) {
  std::string out;
  out += std::string("verify") + (v.async ? (v.locked ? " (asynchronous updates, locked protocol)" : " (asynchronous updates)") : "") + ": " + std::to_string(v.modules) +
         " modules, " + std::to_string(v.states) + " states, " + std::to_string(v.transitions) + " transitions, " +
         Seconds(seconds) + "\n";
  if (!v.complete) out += "  INCOMPLETE: stopped at the state limit; raise --max-states\n";
  if (v.complete && v.max_yield > 0) {
    if (v.deadlocked_states == 0) {
      out += "  maximum yield " + std::to_string(v.max_yield) + " is reachable from every reachable state\n";
    } else {
      out += "  DEADLOCK: from " + std::to_string(v.deadlocked_states) + " state(s) the maximum yield " +
             std::to_string(v.max_yield) + " can no longer be reached, e.g.\n    " + v.example_deadlock + "\n";
    }
  }
  out += std::string("  finished target ") + (v.target_absorbing ? "is absorbing" : "is NOT absorbing") + "\n";
  if (v.stable_wrong.empty()) {
    out += "  no stable non-target structure\n";
  } else {
    out += "  stable non-target structures (no rule can change them):\n";
    for (const std::string& s : v.stable_wrong) out += "    " + s + "\n";
  }
  if (v.async) {
    if (v.wrong_shapes.empty()) {
      out += "  no shape the instant model never forms\n";
    } else {
      out += "  WRONG STRUCTURES: shapes the instant model never forms:\n";
      for (const std::string& s : v.wrong_shapes) out += "    " + s + "\n";
    }
    if (!v.trace.empty()) {
      out += "  shortest trace to a wrong structure (" + std::to_string(v.trace.size() - 1) + " transitions):\n";
      for (size_t i = 0; i < v.trace.size(); ++i) {
        out += "    " + (i + 1 < v.trace.size() ? std::to_string(i + 1) + ". " : std::string()) + v.trace[i] + "\n";
      }
    }
  }
  return out;
}

}  // namespace

std::string PaperText(const SynthReport& r) {
  const synth::Target& t = *r.target;
  const synth::Ruleset& rs = *r.ruleset;
  const int n = t.connectors();
  std::string out = "ruleset: " + r.algorithm;
  if (r.algorithm == "gs" || r.algorithm == "rgs") out += ", S_max " + std::to_string(r.smax);
  out += ", target " + (t.name().empty() ? std::string("(unnamed)") : t.name()) + " (" + std::to_string(t.size()) +
         " modules, " + (t.abstract() ? std::string("abstract") : "N = " + std::to_string(n)) + ")\n";
  auto section = [&](const char* title, auto pred) {
    std::string body;
    for (const Rule& rule : rs.rules()) {
      if (pred(rule)) body += "  " + synth::ToString(rule, n) + "\n";
    }
    if (!body.empty()) out += std::string(title) + ":\n" + body;
  };
  section("links", [](const Rule& x) { return x.kind == RuleKind::kLink; });
  section("updates", [](const Rule& x) { return x.kind == RuleKind::kUpdate && !x.reverse; });
  section("reverse", [](const Rule& x) { return x.is_reverse(); });

  const synth::RuleCounts c = synth::CountRules(rs);
  out += "analysis:\n";
  out += "  rules: " + std::to_string(c.links) + " link, " + std::to_string(c.updates) + " update, " +
         std::to_string(c.unlinks) + " unlink, " + std::to_string(c.reverse_updates) + " reverse-update (" +
         std::to_string(rs.rules().size()) + " in all)\n";
  if (r.analysis) {
    const synth::Analysis& a = *r.analysis;
    out += "  concurrent steps: " + std::to_string(a.schedule_steps) + " (schedule " +
           std::to_string(a.schedule_steps) + ", label depth " + std::to_string(a.label_depth_steps) + ")\n";
    out += "  update propagation depth: " + std::to_string(a.propagation_depth) + "\n";
  }
  out += "  maximum yield: " + std::to_string(synth::MaxYield(r.modules, t.size())) + " with " +
         std::to_string(r.modules) + " modules\n";
  if (!r.final_labels.empty()) {
    out += "  final labels:";
    for (const synth::Label& l : r.final_labels) out += " " + LabelText(l, n);
    out += "\n";
  }
  if (r.invariants) {
    if (r.invariants->empty()) {
      out += "check: invariants I1-I7 hold\n";
    } else {
      out += "check: " + std::to_string(r.invariants->size()) + " violation(s)\n";
      for (const std::string& v : *r.invariants) out += "  " + v + "\n";
    }
  }
  if (r.verify) out += VerifyText(*r.verify, r.verify_seconds);
  return out;
}

nlohmann::json Json(const SynthReport& r) {
  using nlohmann::json;
  const synth::Target& t = *r.target;
  const int n = t.connectors();
  auto rel = [](synth::RelLabel l) { return json::array({l.a, l.h}); };
  json rules = json::array();
  for (const Rule& rule : r.ruleset->rules()) {
    const Rule c = synth::Canonical(rule);
    json j = {{"kind", KindName(c)},
              {"lhs", json::array({rel(c.lhs[0]), rel(c.lhs[1])})},
              {"rhs", json::array({rel(c.rhs[0]), rel(c.rhs[1])})},
              {"text", synth::ToString(c, n)}};
    if (c.p) j["p"] = *c.p;
    rules.push_back(std::move(j));
  }
  const synth::RuleCounts c = synth::CountRules(*r.ruleset);
  json doc = {
      {"format", "flotilla.synth.v1"},
      {"target", {{"name", t.name()}, {"modules", t.size()}, {"connectors", n}, {"abstract", t.abstract()}}},
      {"algorithm", r.algorithm},
      {"smax", r.smax},
      {"rules", std::move(rules)},
      {"counts",
       {{"links", c.links}, {"updates", c.updates}, {"unlinks", c.unlinks}, {"reverse_updates", c.reverse_updates}}},
      {"max_yield", {{"modules", r.modules}, {"yield", synth::MaxYield(r.modules, t.size())}}},
  };
  if (r.analysis) {
    doc["steps"] = {{"schedule", r.analysis->schedule_steps}, {"label_depth", r.analysis->label_depth_steps}};
    doc["propagation_depth"] = r.analysis->propagation_depth;
  }
  if (!r.final_labels.empty()) {
    json labels = json::array();
    for (const synth::Label& l : r.final_labels) labels.push_back(json::array({l.a, l.n}));
    doc["final_labels"] = std::move(labels);
  }
  if (!r.plan.empty()) {
    json plan = json::array();
    for (const synth::PlannedEvent& e : r.plan) {
      const synth::Edge& ed = t.edges()[e.edge];
      plan.push_back({{"bond", json::array({ed.a, ed.b})},
                      {"level", e.level},
                      {"final", e.final},
                      {"propagation_depth", e.propagation_depth}});
    }
    doc["plan"] = std::move(plan);
  }
  if (r.invariants) doc["check"] = {{"ok", r.invariants->empty()}, {"violations", *r.invariants}};
  if (r.verify) {
    const synth::VerifyReport& v = *r.verify;
    doc["verify"] = {{"ok", v.ok()},
                     {"modules", v.modules},
                     {"max_yield", v.max_yield},
                     {"states", v.states},
                     {"transitions", v.transitions},
                     {"complete", v.complete},
                     {"deadlocked_states", v.deadlocked_states},
                     {"example_deadlock", v.example_deadlock},
                     {"target_absorbing", v.target_absorbing},
                     {"stable_wrong", v.stable_wrong},
                     {"async", v.async},
                     {"locked", v.locked},
                     {"wrong_shapes", v.wrong_shapes},
                     {"trace", v.trace},
                     {"seconds", r.verify_seconds}};
  }
  return doc;
}

}  // namespace flotilla::deploy
