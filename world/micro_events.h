// The microscopic model's rejection-free sampler: the same law as the
// step-by-step sampler (world/microscopic.cc), at the cost of its events.
//
// Each encounter of the step-by-step sampler changes something with a
// probability that depends only on the state: summed over the pairs it may
// draw (exactly, in integers), it says how many uneventful encounters come
// before the next eventful one (a geometric draw), and which pair that one
// is (drawn in proportion to its chance). Only the encounters that can fire
// a rule are simulated. Where the chance of a pair cannot be known without
// trying (a link that the geometry refuses, a rule's own probability below
// the largest of those that match), the pair is drawn at its largest chance
// and then tried, as the step-by-step sampler tries it: a thinning, exact in
// law. Its draws differ from the step-by-step sampler's, so a seed gives
// other runs of the same ensemble.
#pragma once

#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "agent/rng.h"
#include "synth/label.h"
#include "synth/ruleset.h"
#include "synth/status.h"
#include "synth/target.h"
#include "world/micro_advance.h"
#include "world/micro_options.h"
#include "world/swarm_state.h"

namespace flotilla::world {

class MicroEventSampler {
 public:
  MicroEventSampler(const synth::Ruleset& rules, const synth::Target& target, const MicroOptions& o,
                    uint64_t seed, uint64_t run);

  // Up to `budget` encounters: the uneventful ones skipped, the first that
  // can change something simulated (it may still change nothing: a thinning).
  StatusOr<MicroAdvance> Advance(uint64_t budget);

  const SwarmState& state() const { return state_; }

 private:
  __extension__ using Wide = __int128;  // exact sums of products of 2^-53 chances and weights

  void Index();
  StatusOr<bool> Pair(uint64_t& skip, uint64_t budget);
  StatusOr<bool> PwEdge(uint64_t& skip, uint64_t budget);
  StatusOr<bool> PwSweep(uint64_t& skip, uint64_t budget);
  uint64_t Skip(double p, uint64_t budget);

  // Links: the weight of every ordered pair of free connectors of two
  // components (a chance in 2^-53 times both connectors' weights), as a
  // chance summed over ordered pairs of modules; one such pair drawn.
  Wide LinkWeight();
  double LinkChance(Wide link);
  StatusOr<bool> FireLink();
  bool DrawLinkPair(int& x, int& cx, int& y, int& cy);
  int DrawConnector(int side);
  bool DrawAnyLinkPair(int& x, int& cx, int& y, int& cy);

  // Unlinks: a bond by its largest chance, fired; or tried as in an encounter.
  int DrawBond();
  std::span<const synth::Match> Reverse(int x, int cx, std::span<const synth::Match>& updates) const;
  uint64_t CandidateOf(int x, int cx) const;  // the largest chance of the bond at (x, cx), in 2^-53
  StatusOr<bool> Unlink(int x, int cx, bool drawn);  // drawn: at the bond's largest chance
  StatusOr<bool> Apply(int x, int cx, synth::Match m, bool unlink);

  bool Keep(uint64_t chance, uint64_t top);  // true with chance / top
  Wide Below(Wide n);

  // The sums kept exact as the swarm changes: the modules of the components
  // of x and y are taken out before a change and put back after it.
  template <class Change>
  StatusOr<bool> Changing(int x, int y, Change change);
  void Remove(const std::vector<int>& modules);
  void Add(const std::vector<int>& modules);
  template <class Each>
  void ForComponents(const std::vector<int>& modules, Each each);
  Wide ComponentPairs(int component);
  void List(int key, int side);
  void Unlist(int key);

  const synth::Ruleset& rules_;
  const MicroOptions& o_;
  SwarmState state_;
  Rng rng_;
  const int n_;        // connectors a module
  const int64_t lcm_;  // a free connector's weight is lcm_ / its module's free connectors

  // Link rules' left sides, indexed; for each, the sides it links to with
  // the largest chance of the rules that match (in 2^-53).
  std::unordered_map<synth::RelLabel, int, synth::RelLabelHash> side_index_;
  std::vector<synth::RelLabel> sides_;
  std::vector<std::vector<std::pair<int, uint64_t>>> partners_;
  // Every free connector (m * n_ + s - 1) with an indexed side, by side.
  std::vector<std::vector<int>> by_side_;
  std::vector<int> side_of_, pos_;  // a connector's side (-1: none) and place in by_side_
  std::vector<int64_t> weight_;     // W: each side's weight over the swarm
  std::vector<Wide> same_;          // each component's pairs of its own connectors
  std::vector<Wide> reach_;         // scratch: R[i] = sum_j q_ij W_j
  std::vector<int64_t> local_;      // scratch: a component's weights by side
  std::vector<uint64_t> bond_c_;    // each bond's unlink chance, at its lower module's connector
  std::vector<int> seen_, touched_;   // scratch
  Wide all_pairs_ = 0;              // sum_i W_i R_i, pairs within components included
  Wide same_sum_ = 0;               // sum over components of their own pairs
  Wide unlink_sum_ = 0;             // sum of the bonds' unlink chances
  int64_t same_pairs_ = 0;          // ordered pairs of modules in one component
};

}  // namespace flotilla::world
