// Scenario files (idl/flotilla.proto Scenario) and command-line overrides,
// resolved into what a simulation needs: the target, the rulesets, the model
// and ensemble options. Every bad value is reported with its position.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "deploy/io/tank_io.h"
#include "flotilla.pb.h"
#include "synth/ruleset.h"
#include "synth/target.h"
#include "world/agent_world.h"
#include "world/ensemble.h"
#include "idl/run_defaults.h"

namespace flotilla::deploy {

// One ruleset of a simulation, with the name it is reported under.
struct NamedRuleset {
  std::string name;  // e.g. "rgs" or "linchpin", or the file's name
  synth::Ruleset ruleset;
};

// How the scenario runs as processes (`flotilla run`).
struct SwarmOptions {
  double real_time_factor = run_defaults::kRealTimeFactor;
  int robots_per_process = 1;     // more than 1: the scaling mode
  double discovery_timeout_s = run_defaults::kDiscoveryTimeoutS;
  double liveliness_lease_s = run_defaults::kLivelinessLeaseS;
  uint32_t domain_id = 0;         // 0: lease a free one
  bool hub = false;               // hub discovery (resolved from "auto", "all", "hub")
  int target_yield = 0;           // the stop condition; 0: the most the living robots allow
  double time_limit_s = 0;        // simulated; 0: none
  double pose_rate_hz = run_defaults::kPoseRateHz;  // spatial worlds
  double late_hop_s = run_defaults::kLateHopS;      // wall: a hop this much late beyond its delay is late
  bool security = false;          // DDS Security (deploy/launch/run_security.h)
  bool virtual_time = false;      // swarm.time "virtual": time granted round by round
  bool restart = false;           // swarm.restart "fresh": a dead agent process started again
};

struct SimSetup {
  std::string name;
  synth::Target target;
  std::vector<NamedRuleset> rulesets;
  world::MicroOptions micro;
  world::EnsembleOptions ensemble;
  bool agents = false;              // level "agents": robot controllers on virtual time
  world::AgentOptions agent;        // for the agent level (modules, steps, sampling as `micro`)
  bool tank = false;                // world "tank" (agent.world is kTank, agent.tank its setup)
  TankConfig tank_config;           // if tank
  pb::Ruleset ruleset_proto;        // the first ruleset, as written into history files
  SwarmOptions swarm;
  std::string scenario_path;        // as given (may be empty)
  bool runs_given = false;          // --runs or the scenario's runs (not the default)
  // What the commands say before they run it (a ruleset file that may
  // never build the target, deploy/io/ruleset_check.h).
  std::vector<std::string> warnings;
};

// Command-line values that override (or stand in for) the scenario file.
struct SimOverrides {
  std::string target_path;
  std::string ruleset_path;
  // In-memory stand-ins for the target and ruleset files (the Python
  // module's objects), taken as those files would be.
  std::optional<synth::Target> target;
  std::optional<NamedRuleset> ruleset;
  std::vector<std::string> compare;  // algorithm names
  std::optional<std::string> algorithm;
  std::optional<int> smax;
  std::optional<int> modules, runs, threads;
  std::optional<uint64_t> steps, sample_every, seed;
  std::optional<std::string> mode;
  std::optional<std::string> sampler;  // steps | events
  std::optional<double> p_rev;
  bool reverse_p_rev = false;
  // The agent level.
  std::optional<std::string> level;  // micro | agents
  std::optional<std::string> world;  // well-mixed | tank
  std::optional<double> duration_s;  // tank: simulated seconds per run
  std::string flow_path;             // tank: a flow field CSV instead of the scenario's
  std::optional<double> encounter_rate_hz, loss, duplication, reordering, link_rate_hz, retry_s, latch_timeout_s,
      unlink_rate_hz;
  std::optional<std::string> link_delay;
  std::optional<std::string> protocol;  // plain | locked
  // The process swarm.
  std::optional<double> real_time_factor, time_limit_s, pose_rate_hz, discovery_timeout_s, late_hop_ms;
  std::optional<int> robots_per_process, target_yield;
  std::optional<uint32_t> domain_id;
  std::optional<std::string> discovery;  // all | hub | auto
  std::optional<bool> secure;            // DDS Security
  std::optional<bool> virtual_time;      // --virtual-time
  std::optional<std::string> restart;    // --restart never|fresh
  // Interventions: a schedule file instead of the scenario's, and the
  // times of some of them (by their place as written: a sweep's
  // intervention.N.at_s).
  std::string schedule_path;
  std::map<int, double> intervention_at_s;
};

// Loads `scenario_path` (may be empty: flags only) and applies `overrides`.
StatusOr<SimSetup> LoadSimSetup(const std::string& scenario_path, const SimOverrides& overrides);

}  // namespace flotilla::deploy
