// A ruleset: the rules a swarm of identical modules runs, in creation order,
// with constant-time lookup of the rules that match a pair of sites.
// Immutable once built, so it can be shared across threads.
#pragma once

#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "synth/rule.h"

namespace flotilla::synth {

// One way a rule matches an ordered pair of sites (x, y): `swapped` false means
// x matches lhs[0] and receives rhs[0] ("+"), true means x matches lhs[1] ("-").
struct Match {
  uint32_t rule;
  bool swapped;
};

class Ruleset {
 public:
  Ruleset() = default;
  Ruleset(int connectors, std::vector<Rule> rules);

  int connectors() const { return connectors_; }
  bool abstract() const { return connectors_ == kAbstract; }
  const std::vector<Rule>& rules() const { return rules_; }
  const Rule& rule(uint32_t i) const { return rules_[i]; }

  // Every (rule, orientation) of `kind` whose left side is matched by x's label
  // rel_x and y's label rel_y. A symmetric left side yields both orientations.
  // The span stays valid as long as the ruleset.
  std::span<const Match> Find(RuleKind kind, RelLabel rel_x, RelLabel rel_y) const;

  // Updates: forward updates and reverse updates share one lookup, since both
  // apply instantly after a change (spec 6.2 UPDATE-CLOSURE).

 private:
  struct Key {
    RelLabel x, y;
    RuleKind kind;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    size_t operator()(const Key& k) const;
  };
  int connectors_ = kAbstract;
  std::vector<Rule> rules_;
  std::unordered_map<Key, std::vector<Match>, KeyHash> index_;
};

struct RuleCounts {
  int links = 0;
  int updates = 0;
  int unlinks = 0;
  int reverse_updates = 0;
  friend bool operator==(const RuleCounts&, const RuleCounts&) = default;
};
RuleCounts CountRules(const Ruleset& rs);

// The mirror-image ruleset: every hop h >= 2 becomes N + 2 - h (spec 7.9.3).
// It builds the mirror images of what `rs` builds.
Ruleset Mirrored(const Ruleset& rs);

// Equal as multisets of rules (spec 1.3).
bool Equal(const Ruleset& a, const Ruleset& b);

// Equal after some bijective renaming of l_a values that fixes 0 (hops are
// unchanged). `rename`, if given, receives the renaming a -> b.
bool Isomorphic(const Ruleset& a, const Ruleset& b,
                std::unordered_map<uint32_t, uint32_t>* rename = nullptr);

// The ruleset in the paper's notation, one rule a line: forward links, then
// forward updates, then reverse rules, each in creation order.
std::string ToPaperString(const Ruleset& rs);

}  // namespace flotilla::synth
