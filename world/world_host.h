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

namespace flotilla::world {

struct WorldConfig {
  uint32_t domain = 0;
  uint32_t run_id = 0;
  int modules = 0;
  int robots_per_host = 1;
  const synth::Ruleset* rules = nullptr;
  const synth::Target* target = nullptr;
  double real_time_factor = 50;
  double latch_timeout_s = 30;
  int target_yield = 0;            // stop at this yield; 0: the most the living robots allow
  double time_limit_s = 0;         // simulated; 0: none
  double discovery_timeout_s = 60; // wall
  double liveliness_lease_s = 1;
  double sample_every_s = 0;       // simulated seconds between yield samples; 0: time_limit / 200 or 10 s
  double pose_rate_hz = 10;        // spatial worlds: pose blocks written per wall second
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
  // A secure run's world credentials (deploy/run_security.h).
  std::optional<bus::SecurityFiles> security;
  // Virtual time: the world grants time to the processes round by round
  // (agent/PROTOCOL.md) instead of running a clock at the factor.
  bool virtual_time = false;
  // Swarm.restart "fresh": once every robot of a process is given up, a new
  // participant claiming that process is taken as its restart (the robots
  // come back fresh); otherwise a process keeps its first participant.
  bool restart = false;
};

// How a run ended (the Clock topic's reason codes).
enum class WorldEnd : uint8_t {
  kTargetYield = 1,
  kTimeLimit = 2,
  kStopped = 3,
  kNotDiscovered = 4,
  kFailed = 5,
  // Another run is on the domain, or two participants claim one process
  // of this run: the world refuses to start (it never runs beside one).
  kConflict = 6,
};
const char* WorldEndName(WorldEnd e);

struct WorldReport {
  WorldEnd end = WorldEnd::kFailed;
  double discovery_wall_s = -1;  // until every robot was seen
  double wall_s = 0;             // running
  double sim_s = 0;
  double first_target_time_s = -1, max_yield_time_s = -1;
  int final_yield = 0, max_yield = 0, target_yield = 0;
  bool target_lowered = false;   // the target (not given) fell with robots lost, below modules / target size
  std::vector<double> sample_time_s;
  std::vector<int> sample_yield;
  uint64_t encounters = 0, contacts = 0, links = 0, unlinks = 0;
  uint64_t relayed = 0;          // link messages forwarded for robots whose direct writer was not matched yet
  uint64_t wrong_structures = 0, bonds_lost = 0, timeout_releases = 0, stale_firings = 0, halves = 0;
  uint64_t label_resets = 0;  // robots back to the initial label after losing a bond without a rule
  std::vector<int> dead;         // robots whose liveliness was lost, in order
  std::vector<int> revived;      // robots given up for dead whose liveliness returned
  int restarts = 0;              // processes taken back as started again (swarm.restart "fresh")
  uint64_t released_on_death = 0;  // latches (contacts and bonds) released because a robot died
  uint64_t events_redelivered = 0;  // rule events heard again (durable history after a new match), dropped
  std::vector<int> undiscovered; // robots never seen (if the discovery timed out)
  std::string conflict;          // kConflict: what was found on the domain
  // Samples refused ("topic: why" -> count): out of range, from a sender
  // that does not host the robot, replayed, unsigned run controls...
  std::map<std::string, uint64_t> rejected;
  History history;               // sorted by coordinator time
};

class WorldHost {
 public:
  static StatusOr<std::unique_ptr<WorldHost>> Create(const WorldConfig& config, std::unique_ptr<Environment> env);
  virtual ~WorldHost() = default;
  virtual WorldReport Run(const std::atomic<bool>& stop) = 0;
};

}  // namespace flotilla::world
