// Shape recognition (docs/grammar.md §5): a canonical identifier of a
// connected structure, invariant to rotation and translation, with mirror
// images distinct and bonds included; and the congruences between structures.
#pragma once

#include <string>
#include <vector>

#include "synth/structure.h"

namespace flotilla::synth {

// Equal for two structures iff a proper rigid motion maps one onto the other,
// bonds onto bonds. Abstract structures (trees) use their AHU encoding. An
// opaque byte string, ordered and hashable.
using ShapeId = std::string;

// `automorphisms`, if given, receives the number of rotations that reach the
// minimum key (1 for abstract structures). The structure must be connected.
ShapeId ShapeIdOf(const Structure& s, int* automorphisms = nullptr);

// The AHU encoding of an unrooted tree of `size` vertices, as "(" + sorted
// child codes + ")" from the centre, the smaller of two centres' codes.
std::string AhuCode(int size, const std::vector<std::pair<int, int>>& edges);

// A congruence maps module i of one structure to module[i] of another, and
// slot s of module i to slot ((s - 1 + slot_shift[i]) mod N) + 1.
struct Congruence {
  std::vector<int> module;
  std::vector<int> slot_shift;
  int MapSlot(int i, int s, int connectors) const {
    if (connectors == 0 || s == 0) return s;
    return (s - 1 + slot_shift[i]) % connectors + 1;
  }
};

// All congruences from `from` onto `to`, in lexicographic order of `module`,
// at most `limit` of them. `from` must be numbered so that every module after
// the first is bonded to an earlier one (a build order); both are trees.
std::vector<Congruence> Congruences(const Structure& from, const Structure& to,
                                    size_t limit = 1u << 16);

}  // namespace flotilla::synth
