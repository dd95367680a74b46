// The flotilla-world DDS adapter: owns simulated time (a real-time factor
// on CLOCK_MONOTONIC, published as the clock topic), drives an Environment
// (well-mixed, or the tank) and the LatchTable, tells robots of contacts and
// releases, takes their latch requests and rule events, and notices robots
// whose liveliness is lost and releases their latches. It waits until every
// robot is discovered before starting the clock.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "idl/bus.h"
#include "synth/ruleset.h"
#include "synth/status.h"
#include "synth/target.h"
#include "world/environment.h"
#include "world/history.h"
#include "idl/run_defaults.h"
#include "world/world_report.h"

namespace flotilla::world {

// A live intervention as the world takes it: what to do, and its bytes on
// flotilla_intervention (opaque here).
struct LiveIntervention {
  agent::Intervention what;
  std::string wire;
};

struct WorldConfig {
  uint32_t domain = 0;
  uint32_t run_id = 0;
  int modules = 0;
  int robots_per_host = 1;
  int mailbox_group = 1;  // processes sharing a partition (bus::MailboxGroup): one latch and relay writer each
  const synth::Ruleset* rules = nullptr;
  const synth::Target* target = nullptr;
  double real_time_factor = run_defaults::kRealTimeFactor;
  double latch_timeout_s = run_defaults::kLatchTimeoutS;
  int target_yield = 0;            // stop at this yield; 0: the most the living robots allow
  double time_limit_s = 0;         // simulated; 0: none
  double discovery_timeout_s = run_defaults::kDiscoveryTimeoutS;
  double liveliness_lease_s = run_defaults::kLivelinessLeaseS;
  double sample_every_s = 0;       // simulated seconds between yield samples; 0: time_limit / 200 or 10 s
  double pose_rate_hz = run_defaults::kPoseRateHz;
  // What the run is, for observers without its run folder (opaque here: a
  // serialized RunPlan), published once on flotilla_run_info.
  std::string run_info;
  // Run controls are taken only when signed with this (idl/control_auth.h);
  // none: every run control is refused.
  std::optional<std::array<uint8_t, 32>> control_key;
  // Monitors started with the run (recording it): the clock waits up to
  // observer_wait_s (wall) for each to hear every process.
  int observers = 0;
  double observer_wait_s = 10;
  // A secure run's world credentials (deploy/launch/run_security.h).
  std::optional<bus::SecurityFiles> security;
  // Virtual time: the world grants time to the processes round by round
  // (agent/PROTOCOL.md) instead of running a clock at the factor.
  bool virtual_time = false;
  // Swarm.restart "fresh": once every robot of a process is given up, a new
  // participant claiming that process is taken as its restart (the robots
  // come back fresh); otherwise a process keeps its first participant.
  bool restart = false;
  // The run's schedule (agent/intervention.h), in time order: the world
  // records each at its time and kills what it kills; the agents change
  // their links themselves, from the same plan.
  std::vector<agent::Intervention> interventions;
  // Each of them as observers read it (opaque here: a serialized
  // AppliedIntervention without its time, as run_info is a plan), written
  // on flotilla_intervention when it happens.
  std::vector<std::string> intervention_wire;
  // Reads a live intervention from a run control's bytes as intervention
  // `index` (what to do, and what flotilla_intervention carries): the
  // format is the caller's. Unset: live interventions are refused.
  std::function<StatusOr<LiveIntervention>(const uint8_t* data, size_t size, int index)> parse_intervention;
};

class WorldHost {
 public:
  static StatusOr<std::unique_ptr<WorldHost>> Create(const WorldConfig& config, std::unique_ptr<Environment> env);
  virtual ~WorldHost() = default;
  virtual WorldReport Run(const std::atomic<bool>& stop) = 0;
};

}  // namespace flotilla::world
