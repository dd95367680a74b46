#include "deploy/io/ruleset_io.h"

#include <map>
#include <set>
#include <tuple>

#include "deploy/io/target_io.h"

namespace flotilla::deploy {

namespace {

pb::RelLabel ToProto(synth::RelLabel l) {
  pb::RelLabel m;
  m.set_a(l.a);
  m.set_h(l.h);
  return m;
}

pb::Rule::Kind ToProto(synth::RuleKind k) {
  switch (k) {
    case synth::RuleKind::kLink: return pb::Rule::LINK;
    case synth::RuleKind::kUpdate: return pb::Rule::UPDATE;
    case synth::RuleKind::kUnlink: return pb::Rule::UNLINK;
  }
  return pb::Rule::KIND_UNSPECIFIED;
}

}  // namespace

pb::Ruleset RulesetToProto(const synth::Synthesis& s, const synth::Target& t, bool canonical) {
  pb::Ruleset msg;
  msg.set_name(t.name());
  msg.set_connectors(static_cast<uint32_t>(t.connectors()));
  msg.set_algorithm(std::string(synth::NameOf(s.options.algorithm)));
  msg.set_smax(static_cast<uint32_t>(s.options.smax));
  for (const synth::Rule& r : s.ruleset.rules()) {
    const synth::Rule c = canonical ? synth::Canonical(r) : r;
    pb::Rule* m = msg.add_rule();
    m->set_kind(ToProto(c.kind));
    *m->mutable_l1() = ToProto(c.lhs[0]);
    *m->mutable_l2() = ToProto(c.lhs[1]);
    *m->mutable_r1() = ToProto(c.rhs[0]);
    *m->mutable_r2() = ToProto(c.rhs[1]);
    if (c.reverse) m->set_reverse(true);
    if (c.p) m->set_p(*c.p);
  }
  *msg.mutable_target() = TargetToProto(t);
  return msg;
}

StatusOr<RulesetFile> RulesetFromProto(const pb::Ruleset& msg, const SourceMap& where) {
  if (!msg.has_target()) {
    return Status::InvalidArgument(where.path() + ": the ruleset has no 'target' (the structure it builds)");
  }
  auto target = TargetFromProto(msg.target(), where.Nested("target"));
  if (!target.ok()) return target.status();
  const int n = static_cast<int>(msg.connectors());
  if (n != target->connectors()) {
    return Status::InvalidArgument(where.At("connectors") + ": the ruleset is for N = " + std::to_string(n) +
                                   " but its target has N = " + std::to_string(target->connectors()));
  }
  std::vector<synth::Rule> rules;
  std::set<uint32_t> produced{0};
  for (int i = 0; i < msg.rule_size(); ++i) {
    const pb::Rule& m = msg.rule(i);
    const std::string at = where.At("rule", i) + ": rule " + std::to_string(i);
    synth::Rule r;
    switch (m.kind()) {
      case pb::Rule::LINK: r.kind = synth::RuleKind::kLink; break;
      case pb::Rule::UPDATE: r.kind = synth::RuleKind::kUpdate; break;
      case pb::Rule::UNLINK: r.kind = synth::RuleKind::kUnlink; break;
      default: return Status::InvalidArgument(at + ": 'kind' must be LINK, UPDATE or UNLINK");
    }
    if (m.reverse() && r.kind != synth::RuleKind::kUpdate) {
      return Status::InvalidArgument(at + ": only an UPDATE can be a reverse update");
    }
    r.reverse = m.reverse();
    if (m.has_p()) {
      if (!(m.p() > 0.0 && m.p() <= 1.0)) {
        return Status::InvalidArgument(at + ": probability " + std::to_string(m.p()) + " is outside (0, 1]");
      }
      r.p = m.p();
    }
    const pb::RelLabel* labels[4] = {&m.l1(), &m.l2(), &m.r1(), &m.r2()};
    synth::RelLabel* out[4] = {&r.lhs[0], &r.lhs[1], &r.rhs[0], &r.rhs[1]};
    for (int k = 0; k < 4; ++k) {
      const uint32_t h = labels[k]->h();
      if (n == 0 ? h != 0 : h > static_cast<uint32_t>(n)) {
        return Status::InvalidArgument(at + ": hop " + std::to_string(h) + " is outside " +
                                       (n == 0 ? std::string("0 (abstract ruleset)") : "0.." + std::to_string(n)));
      }
      *out[k] = {labels[k]->a(), static_cast<uint16_t>(h)};
    }
    produced.insert(r.rhs[0].a);
    produced.insert(r.rhs[1].a);
    rules.push_back(r);
  }
  // One left side, one rule (kind, reverse flag, the unordered pair of
  // labels): otherwise which one fires is arbitrary.
  std::map<std::tuple<int, bool, std::pair<uint32_t, uint16_t>, std::pair<uint32_t, uint16_t>>, int> sides;
  for (int i = 0; i < msg.rule_size(); ++i) {
    const synth::Rule& r = rules[i];
    auto a = std::pair{r.lhs[0].a, r.lhs[0].h}, b = std::pair{r.lhs[1].a, r.lhs[1].h};
    if (b < a) std::swap(a, b);
    if (auto [it, fresh] = sides.emplace(std::tuple{static_cast<int>(r.kind), r.reverse, a, b}, i); !fresh) {
      return Status::InvalidArgument(where.At("rule", i) + ": rule " + std::to_string(i) + " has the left side of rule " +
                                     std::to_string(it->second) + ": which of them fires would be arbitrary");
    }
  }
  for (int i = 0; i < msg.rule_size(); ++i) {
    for (const synth::RelLabel& l : rules[i].lhs) {
      if (!produced.count(l.a)) {
        return Status::InvalidArgument(where.At("rule", i) + ": rule " + std::to_string(i) + " reads label " +
                                       std::to_string(l.a) + ", which no rule ever produces");
      }
    }
  }
  RulesetFile f{msg.name(), msg.algorithm(), static_cast<int>(msg.smax()), synth::Ruleset(n, std::move(rules)),
                std::move(target).value()};
  return f;
}

StatusOr<RulesetFile> LoadRuleset(const std::string& path) {
  auto parsed = LoadTextproto<pb::Ruleset>(path);
  if (!parsed.ok()) return parsed.status();
  return RulesetFromProto(parsed->message, parsed->map());
}

}  // namespace flotilla::deploy
