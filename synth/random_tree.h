// Random lattice trees for property tests and benchmarks (docs/grammar.md §7.9.1):
// grown cell by cell on the square lattice, each new cell touching exactly one
// occupied cell, so that no two cells are adjacent without a bond.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "synth/target.h"

namespace flotilla::synth {

// Cells of a random tree of `size` modules; a pure function of the seed.
std::vector<std::pair<int, int>> RandomTreeCells(int size, uint64_t seed);

// The target (N = 4) of those cells, bonded wherever cells touch.
Target RandomTree(int size, uint64_t seed);

// Target of arbitrary lattice cells, bonded wherever cells touch. The cells
// must form a tree with no adjacency outside bonds.
StatusOr<Target> LatticeTree(const std::vector<std::pair<int, int>>& cells, std::string name = "");

}  // namespace flotilla::synth
