#include "synth/ruleset.h"

#include <algorithm>
#include <functional>
#include <set>

namespace flotilla::synth {

size_t Ruleset::KeyHash::operator()(const Key& k) const {
  uint64_t h = (static_cast<uint64_t>(k.x.a) << 32) ^ (static_cast<uint64_t>(k.y.a) << 4);
  h ^= (static_cast<uint64_t>(k.x.h) << 48) ^ (static_cast<uint64_t>(k.y.h) << 56) ^
       static_cast<uint64_t>(k.kind);
  return std::hash<uint64_t>()(h * 0x9E3779B97F4A7C15ull);
}

Ruleset::Ruleset(int connectors, std::vector<Rule> rules)
    : connectors_(connectors), rules_(std::move(rules)) {
  for (uint32_t i = 0; i < rules_.size(); ++i) {
    const Rule& r = rules_[i];
    // Updates and reverse updates are looked up together (both kUpdate).
    index_[{r.lhs[0], r.lhs[1], r.kind}].push_back({i, false});
    index_[{r.lhs[1], r.lhs[0], r.kind}].push_back({i, true});
  }
}

std::span<const Match> Ruleset::Find(RuleKind kind, RelLabel rel_x, RelLabel rel_y) const {
  auto it = index_.find({rel_x, rel_y, kind});
  if (it == index_.end()) return {};
  return it->second;
}

RuleCounts CountRules(const Ruleset& rs) {
  RuleCounts c;
  for (const Rule& r : rs.rules()) {
    switch (r.kind) {
      case RuleKind::kLink: ++c.links; break;
      case RuleKind::kUnlink: ++c.unlinks; break;
      case RuleKind::kUpdate: (r.reverse ? c.reverse_updates : c.updates)++; break;
    }
  }
  return c;
}

namespace {

std::multiset<RuleKey> KeysOf(const Ruleset& rs) {
  std::multiset<RuleKey> keys;
  for (const Rule& r : rs.rules()) keys.insert(KeyOf(r));
  return keys;
}

}  // namespace

Ruleset Mirrored(const Ruleset& rs) {
  std::vector<Rule> rules = rs.rules();
  for (Rule& r : rules) {
    for (RelLabel* l : {&r.lhs[0], &r.lhs[1], &r.rhs[0], &r.rhs[1]}) {
      if (l->h >= 2) l->h = static_cast<uint16_t>(rs.connectors() + 2 - l->h);
    }
  }
  return Ruleset(rs.connectors(), std::move(rules));
}

bool Equal(const Ruleset& a, const Ruleset& b) {
  return a.connectors() == b.connectors() && KeysOf(a) == KeysOf(b);
}

// Backtracking: each rule of `a` is paired with an unused rule of `b` of the
// same kind whose labels extend the partial renaming consistently. Rulesets
// are small (tens of rules) and labels constrain the search quickly.
bool Isomorphic(const Ruleset& a, const Ruleset& b,
                std::unordered_map<uint32_t, uint32_t>* rename) {
  if (a.connectors() != b.connectors() || a.rules().size() != b.rules().size()) return false;
  std::vector<RuleKey> ka, kb;
  for (const Rule& r : a.rules()) ka.push_back(KeyOf(r));
  for (const Rule& r : b.rules()) kb.push_back(KeyOf(r));
  std::vector<bool> used(kb.size(), false);
  std::unordered_map<uint32_t, uint32_t> fwd{{0, 0}}, bwd{{0, 0}};

  // Tries to map label x (of a) to y (of b); records additions for undo.
  auto bind = [&](uint32_t x, uint32_t y, std::vector<uint32_t>& added) {
    auto f = fwd.find(x);
    auto g = bwd.find(y);
    if (f != fwd.end() || g != bwd.end()) {
      return f != fwd.end() && g != bwd.end() && f->second == y && g->second == x;
    }
    fwd[x] = y;
    bwd[y] = x;
    added.push_back(x);
    return true;
  };
  auto unbind = [&](const std::vector<uint32_t>& added) {
    for (uint32_t x : added) {
      bwd.erase(fwd[x]);
      fwd.erase(x);
    }
  };
  // Both transition orders of a rule key, since renaming may change the sort.
  auto try_pair = [&](const RuleKey& x, const RuleKey& y, bool flip, std::vector<uint32_t>& added) {
    if (x.kind != y.kind || x.reverse != y.reverse) return false;
    const RelLabel* yl[4] = {&y.l0, &y.r0, &y.l1, &y.r1};
    if (flip) {
      yl[0] = &y.l1; yl[1] = &y.r1; yl[2] = &y.l0; yl[3] = &y.r0;
    }
    const RelLabel* xl[4] = {&x.l0, &x.r0, &x.l1, &x.r1};
    for (int i = 0; i < 4; ++i) {
      if (xl[i]->h != yl[i]->h || !bind(xl[i]->a, yl[i]->a, added)) return false;
    }
    return true;
  };

  std::function<bool(size_t)> solve = [&](size_t i) -> bool {
    if (i == ka.size()) return true;
    for (size_t j = 0; j < kb.size(); ++j) {
      if (used[j]) continue;
      for (bool flip : {false, true}) {
        std::vector<uint32_t> added;
        if (try_pair(ka[i], kb[j], flip, added)) {
          used[j] = true;
          if (solve(i + 1)) return true;
          used[j] = false;
        }
        unbind(added);
      }
    }
    return false;
  };
  if (!solve(0)) return false;
  if (rename) *rename = fwd;
  return true;
}

std::string ToPaperString(const Ruleset& rs) {
  std::string out;
  auto emit = [&](auto pred) {
    for (const Rule& r : rs.rules()) {
      if (pred(r)) out += ToString(r, rs.connectors()) + "\n";
    }
  };
  emit([](const Rule& r) { return r.kind == RuleKind::kLink; });
  emit([](const Rule& r) { return r.kind == RuleKind::kUpdate && !r.reverse; });
  emit([](const Rule& r) { return r.is_reverse(); });
  return out;
}

}  // namespace flotilla::synth
