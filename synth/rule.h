// A binary rule of the extended graph grammar (docs/grammar.md §1.3):
// (kind, lhs1, lhs2 -> rhs1, rhs2). The module matching lhs[i] receives rhs[i].
#pragma once

#include <compare>
#include <optional>
#include <string>

#include "synth/label.h"

namespace flotilla::synth {

enum class RuleKind : uint8_t { kLink, kUpdate, kUnlink };

struct Rule {
  RuleKind kind = RuleKind::kLink;
  RelLabel lhs[2];
  RelLabel rhs[2];
  // A reverse update: undoes forward updates after an unlink (spec 3.7).
  bool reverse = false;
  // Probability when matched; unset means the simulator's default for the kind.
  std::optional<double> p;

  // Unlink rules and reverse updates are the reverse rules of a ruleset.
  bool is_reverse() const { return kind == RuleKind::kUnlink || reverse; }
};

// The rule's identity: kind, reverse flag and the unordered pair of
// transitions {(lhs0 -> rhs0), (lhs1 -> rhs1)}, sorted so that equal rules
// compare equal whatever their orientation. Probabilities are not identity.
struct RuleKey {
  RuleKind kind;
  bool reverse;
  RelLabel l0, r0, l1, r1;
  friend auto operator<=>(const RuleKey&, const RuleKey&) = default;
};
RuleKey KeyOf(const Rule& r);

// The rule with its two transitions sorted by lhs (l_a first, then h), as the
// paper prints it.
Rule Canonical(const Rule& r);

// Paper notation: link "l1 l2 -> r1-r2", update "l1-l2 -> r1-r2",
// unlink "l1-l2 -> r1 r2"; abstract labels print as l_a alone.
std::string ToString(const Rule& r, int connectors);

}  // namespace flotilla::synth
