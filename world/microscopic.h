// The paper's microscopic model (docs/grammar.md §6.2): random pairwise
// encounters in a perfectly mixed swarm. One run is a pure function of
// (ruleset, target, options, seed, run index).
#pragma once

#include <atomic>
#include <cstdint>
#include <string_view>
#include <optional>
#include <vector>

#include "synth/ruleset.h"
#include "synth/status.h"
#include "synth/target.h"
#include "world/swarm_state.h"

namespace flotilla::world {

enum class MicroMode {
  kPair,     // a uniform pair: link attempt across components, unlink attempt if bonded
  kPwEdge,   // a pair across components, then one uniform bond's unlink attempt
  kPwSweep,  // a pair across components, then every unlinkable bond with p_rev
};
std::string_view NameOf(MicroMode m);
std::optional<MicroMode> ParseMicroMode(std::string_view name);

struct MicroOptions {
  int modules = 24;
  MicroMode mode = MicroMode::kPair;
  double p_rev = 0.01;            // probability of an unlink rule without its own p
  uint64_t steps = 100000;        // encounters per run
  uint64_t sample_every = 500;    // steps between yield samples (step 0 included)
  int stop_at_yield = 0;          // end a run once its yield reaches this (0: run all steps)
  // Spec 1.6's alternative: reverse updates are not instant but fire, like
  // unlinks, when their bond is drawn, with p_rev.
  bool reverse_updates_with_p_rev = false;
};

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
