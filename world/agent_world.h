// The agent level on virtual time: one controller per robot (agent/), the
// emulated link between latched connectors, and a world that brings robots
// into contact and keeps or releases latches on their word: well-mixed
// encounters, or the Bullet tank (world/tank.h).
// A discrete-event simulation: a run is a pure function of its seed.
#pragma once

#include <atomic>
#include <memory>
#include <optional>

#include "agent/controller.h"
#include "agent/intervention.h"
#include "agent/link_model.h"
#include "synth/ruleset.h"
#include "synth/target.h"
#include "world/flow_field.h"
#include "world/agent_trace.h"
#include "world/history.h"
#include "world/microscopic.h"
#include "world/tank_model.h"

namespace flotilla::world {

enum class WorldKind { kWellMixed, kTank };

// The tank world of a run: its model and its (shared, const) flow field.
struct TankSetup {
  TankModel model;
  std::shared_ptr<const FlowField> flow;
  int threads = 1;  // within one run's tank (world/tank.h); results do not depend on it
};

struct AgentOptions {
  int modules = 24;
  WorldKind world = WorldKind::kWellMixed;
  TankSetup tank;                   // world kTank
  double encounter_rate_hz = 1.0;   // encounters per simulated second, whole swarm (well-mixed)
  uint64_t steps = 100000;          // encounters per run; in the tank, physics steps
  uint64_t sample_every = 500;      // steps between yield samples
  double latch_timeout_s = 30;      // a contact not kept by both robots by then is released
  // Unlink attempts per bond per second. Unset: the microscopic pair mode's
  // rate, encounter_rate / (n (n - 1) / 2), so that the two levels agree.
  std::optional<double> unlink_rate_hz;
  agent::LinkOptions link;
  // The link's changes over time (agent/intervention.h); kills are the
  // process swarm's only (flotilla run).
  std::vector<agent::Intervention> interventions;
  agent::ControllerOptions controller;
  bool record_history = false;
  int stop_at_yield = 0;            // end a run once its yield reaches this (0: never)
  double time_limit_s = 0;          // end a run at this simulated time (0: only steps end it)
  AgentTrace* trace = nullptr;      // shown everything as it happens (one run's own)
};

// What went wrong in a run, by kind (the propagation-delay study counts them).
struct AgentFaults {
  uint64_t wrong_structures = 0;    // components not of the target's shape at its size, or larger
  uint64_t aborted = 0;             // transactions that ended without a rule applied
  uint64_t timeout_releases = 0;    // latches released because a contact or a peer timed out
  uint64_t lost_latches = 0;        // latches lost while one half waited for the other
  uint64_t stale_firings = 0;       // link rules fired while an update was still due in a sub-assembly
  uint64_t bonds_lost = 0;          // bonds released without an unlink rule
  uint64_t label_resets = 0;        // robots back to the initial label after such a loss
  uint64_t messages = 0;            // messages sent over links
  uint64_t numerical_resets = 0;    // tank: bodies put back after a NaN

  // Summed over runs.
  AgentFaults& operator+=(const AgentFaults& o) {
    wrong_structures += o.wrong_structures;
    aborted += o.aborted;
    timeout_releases += o.timeout_releases;
    lost_latches += o.lost_latches;
    stale_firings += o.stale_firings;
    bonds_lost += o.bonds_lost;
    label_resets += o.label_resets;
    messages += o.messages;
    numerical_resets += o.numerical_resets;
    return *this;
  }
};

struct AgentRunResult {
  RunResult run;                    // yield samples by encounter, as the microscopic model
  std::vector<double> sample_time_s;  // simulated time of each sample
  double first_target_time_s = -1, max_yield_time_s = -1, end_time_s = 0;
  AgentFaults faults;
  History history;                  // if record_history
};

AgentRunResult RunAgents(const synth::Ruleset& rules, const synth::Target& target, const AgentOptions& options,
                         uint64_t seed, uint64_t run_index, const std::atomic<bool>* stop = nullptr);

}  // namespace flotilla::world
