// How a run of the microscopic model is asked for: its swarm, encounter
// model, sampler, reverse-rule chance, length and samples.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace flotilla::world {

enum class MicroMode {
  kPair,     // a uniform pair: link attempt across components, unlink attempt if bonded
  kPwEdge,   // a pair across components, then one uniform bond's unlink attempt
  kPwSweep,  // a pair across components, then every unlinkable bond with p_rev
};
std::string_view NameOf(MicroMode m);
std::optional<MicroMode> ParseMicroMode(std::string_view name);

// How a run's encounters are drawn; both give the model's law.
enum class MicroSampler {
  kSteps,   // every encounter drawn and tried (a seed gives the numbers it always gave)
  kEvents,  // rejection-free: only encounters that can fire a rule (world/micro_events.h)
};
std::string_view NameOf(MicroSampler s);
std::optional<MicroSampler> ParseMicroSampler(std::string_view name);

struct MicroOptions {
  int modules = 24;
  MicroMode mode = MicroMode::kPair;
  MicroSampler sampler = MicroSampler::kSteps;
  double p_rev = 0.01;            // probability of an unlink rule without its own p
  uint64_t steps = 100000;        // encounters per run
  uint64_t sample_every = 500;    // steps between yield samples (step 0 included)
  int stop_at_yield = 0;          // end a run once its yield reaches this (0: run all steps)
  // Spec 1.6's alternative: reverse updates are not instant but fire, like
  // unlinks, when their bond is drawn, with p_rev.
  bool reverse_updates_with_p_rev = false;
};

}  // namespace flotilla::world
