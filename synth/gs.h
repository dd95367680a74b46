// Stage I, Grow Subtrees (docs/grammar.md §2.2): link rules that build the target
// from sub-assemblies of at most S_max modules, each distinctly labelled.
// Also the blocks and plan that Stage II (RGS) and the schedules build on.
#pragma once

#include <vector>

#include "synth/label.h"
#include "synth/rule.h"
#include "synth/target.h"

namespace flotilla::synth {

// One link event of the GS plan: grow (v recruited into k's sub-assembly) or
// join (two separately built sub-assemblies meet). k is the GS-parent end.
struct PlanEvent {
  bool join = false;
  int k = 0, v = 0;
  int edge = 0;
};

// A block: the vertices connected by grow rules, built serially.
struct Block {
  int root = 0;
  std::vector<int> vertices;    // build order: root, then each grow's child
  std::vector<int> grow_edges;  // in creation order
};

struct GsResult {
  std::vector<Rule> links;          // creation order (= ascending labels)
  std::vector<PlanEvent> plan;      // creation order
  std::vector<Block> blocks;        // in GS discovery order of their roots
  std::vector<int> block_of;        // vertex -> index into blocks
  std::vector<int> edge_pre;        // edge -> its index in GS pre-order
  std::vector<int> parent;          // GS tree parent, -1 for the root
  std::vector<int> depth;           // GS tree depth, 0 for the root
  std::vector<Label> final_labels;  // labels of the finished target
};

// The relative label a forward rule writes: (a, 1), or (a, 0) when abstract.
inline RelLabel Fresh(uint32_t a, int connectors) {
  return {a, static_cast<uint16_t>(connectors == kAbstract ? 0 : 1)};
}

// Runs GS from `root` with sub-assemblies of at most `smax` (>= 1) modules,
// visiting neighbours in ascending vertex index.
GsResult GrowSubtrees(const Target& t, int root, int smax);

}  // namespace flotilla::synth
