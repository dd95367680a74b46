// Extended labels (l_a, l_n) and relative extended labels (l_a, l_h), with the
// hop convention and write-back of docs/grammar.md §1.2.
#pragma once

#include <compare>
#include <cstdint>
#include <functional>
#include <string>

namespace flotilla::synth {

// Connectors per module; kAbstract marks an abstract graph (no slots).
inline constexpr int kAbstract = 0;

// A module's internal state: control state a and the index n (1..N) of the
// most recently engaged connector, 0 for an isolated module.
struct Label {
  uint32_t a = 0;
  uint16_t n = 0;
  friend auto operator<=>(const Label&, const Label&) = default;
};

// What a module communicates across connector c: (a, h), h the relative hop
// number 1..N, 0 iff nothing is engaged. Abstract labels always have h = 0.
struct RelLabel {
  uint32_t a = 0;
  uint16_t h = 0;
  friend auto operator<=>(const RelLabel&, const RelLabel&) = default;
};

// rel(v, c) = (l_a, ((l_n - c) mod N) + 1), and h = 0 iff l_n = 0.
constexpr RelLabel Rel(Label l, int c, int connectors) {
  if (connectors == kAbstract || l.n == 0) return {l.a, 0};
  const int d = ((static_cast<int>(l.n) - c) % connectors + connectors) % connectors;
  return {l.a, static_cast<uint16_t>(d + 1)};
}

// The inverse of Rel: the label a module holds after receiving g through c.
constexpr Label WriteBack(RelLabel g, int c, int connectors) {
  if (connectors == kAbstract || g.h == 0) return {g.a, 0};
  const int n = ((c + g.h - 2) % connectors + connectors) % connectors;
  return {g.a, static_cast<uint16_t>(n + 1)};
}

// "(a,h)" for extended labels, "a" for abstract ones.
std::string ToString(RelLabel l, int connectors);

struct RelLabelHash {
  size_t operator()(RelLabel l) const {
    return std::hash<uint64_t>()((static_cast<uint64_t>(l.a) << 16) | l.h);
  }
};

}  // namespace flotilla::synth
