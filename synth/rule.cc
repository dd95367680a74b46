#include "synth/rule.h"

#include <utility>

namespace flotilla::synth {

Rule Canonical(const Rule& r) {
  Rule c = r;
  if (std::pair(r.lhs[1], r.rhs[1]) < std::pair(r.lhs[0], r.rhs[0])) {
    std::swap(c.lhs[0], c.lhs[1]);
    std::swap(c.rhs[0], c.rhs[1]);
  }
  return c;
}

RuleKey KeyOf(const Rule& r) {
  const Rule c = Canonical(r);
  return {c.kind, c.reverse, c.lhs[0], c.rhs[0], c.lhs[1], c.rhs[1]};
}

std::string ToString(const Rule& r, int connectors) {
  const Rule c = Canonical(r);
  auto s = [connectors](RelLabel l) { return ToString(l, connectors); };
  const char* left_sep = c.kind == RuleKind::kLink ? " " : "-";
  const char* right_sep = c.kind == RuleKind::kUnlink ? " " : "-";
  return s(c.lhs[0]) + left_sep + s(c.lhs[1]) + " -> " + s(c.rhs[0]) + right_sep + s(c.rhs[1]);
}

}  // namespace flotilla::synth
