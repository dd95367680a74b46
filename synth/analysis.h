// What a ruleset does for its target: rule counts, concurrent steps (by the
// schedule and by label depth, docs/grammar.md §1.7), update-propagation depth,
// and maximum yield.
#pragma once

#include <vector>

#include "synth/ruleset.h"
#include "synth/synthesis.h"

namespace flotilla::synth {

// Label depth (spec 1.7): d(0) = 0; a link gives its products 1 + max of its
// left side's depths, an update gives the max; reverse rules are ignored.
// Returns the largest depth among `final_labels`, or -1 if one of them is
// never produced by the forward rules.
int LabelDepthSteps(const Ruleset& rs, const std::vector<Label>& final_labels);

struct Analysis {
  RuleCounts counts;
  int schedule_steps = 0;     // from the synthesis schedule
  int label_depth_steps = 0;  // from the rules alone; equal to the above (I7)
  int propagation_depth = 0;  // hops of the longest update chain after one link event
  int target_size = 0;
};
Analysis Analyze(const Synthesis& s, const Target& t);

// floor(modules / |V|): the most finished copies a swarm can hold.
inline int MaxYield(int modules, int target_size) { return target_size > 0 ? modules / target_size : 0; }

}  // namespace flotilla::synth
