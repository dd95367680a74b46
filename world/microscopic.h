// The paper's microscopic model (docs/grammar.md §6.2): random pairwise
// encounters in a perfectly mixed swarm. One run is a pure function of
// (ruleset, target, options, seed, run index).
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "synth/ruleset.h"
#include "synth/status.h"
#include "synth/target.h"
#include "world/micro_options.h"
#include "world/swarm_state.h"

namespace flotilla::world {

struct RunResult {
  Status status;                       // not OK: the ruleset misbehaved (closure error)
  std::vector<uint16_t> yield;         // at steps 0, sample_every, ..., up to steps
  int64_t first_target_step = -1;      // -1: never
  int64_t max_yield_step = -1;         // first step at the maximum yield, -1: never
  uint64_t steps = 0;                  // steps run (less than asked if stopped)
  uint64_t null_steps = 0;
  int final_yield = 0;                 // yield when the run ended
  int64_t links_at_max_yield = -1;     // formation events until the maximum yield, -1: never
  SwarmCounters counters;
  bool interrupted = false;
};

// Runs one simulation; `stop`, if given and set, ends it early (interrupted).
RunResult RunMicroscopic(const synth::Ruleset& rules, const synth::Target& target, const MicroOptions& options,
                         uint64_t seed, uint64_t run_index, const std::atomic<bool>* stop = nullptr);

}  // namespace flotilla::world
