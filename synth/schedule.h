// The block-level Linchpin join schedule (docs/grammar.md §2.7), shared by
// Linchpin (blocks of one vertex) and Stage II of RGS (GS blocks).
#pragma once

#include <vector>

#include "synth/gs.h"
#include "synth/target.h"

namespace flotilla::synth {

// A join of two blocks along a target edge. `first` receives the first fresh
// label (l+1), `second` the other. Level 1 is the first concurrent step.
struct ScheduledJoin {
  int edge = 0;
  int first = 0, second = 0;
  int level = 0;
  bool final = false;  // the finishing rule
};

// Which endpoint of a join gets the first fresh label.
enum class JoinOrientation {
  kSize,      // Linchpin: the smaller piece first (ties: the non-handle piece; FINAL: GS parent)
  kGsParent,  // RGS: the GS-parent endpoint first
};

// Joins in (level, pre-order) order, the FINAL one last; empty if the target
// is one block. ready[b] is the level at which block b is complete.
std::vector<ScheduledJoin> ScheduleJoins(const Target& t, const GsResult& gs,
                                         const std::vector<int>& ready,
                                         JoinOrientation orientation);

}  // namespace flotilla::synth
