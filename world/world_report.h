// What a run of the process world reports when it ends (world.json, the
// launcher's summary): how it ended, its times, yields and counts, the
// robots it gave up and took back, the samples it refused, and the history.
// Plain data: the DDS adapter (world_host.h) fills it.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "world/history.h"

namespace flotilla::world {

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

// Virtual time's rounds: how many there were, how many processes took part
// and how many events (rule events, latch requests, link messages and latch
// states delivered) each carried, and the wall time from grant to the last
// report.
struct RoundCost {
  uint64_t rounds = 0, processes = 0, events = 0;
  double wall_s = 0;
};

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
  std::vector<int> dead;         // robots whose liveliness was lost, or killed, in order
  std::vector<int> killed;       // of them, robots the schedule killed, in order
  std::vector<int> revived;      // robots given up for dead whose liveliness returned
  int restarts = 0;              // processes taken back as started again (swarm.restart "fresh")
  uint64_t released_on_death = 0;  // latches (contacts and bonds) released because a robot died
  uint64_t events_redelivered = 0;  // rule events heard again (durable history after a new match), dropped
  std::vector<int> undiscovered; // robots never seen (if the discovery timed out)
  RoundCost rounds;              // virtual time only
  std::string conflict;          // kConflict: what was found on the domain
  // Samples refused ("topic: why" -> count): out of range, from a sender
  // that does not host the robot, replayed, unsigned run controls...
  std::map<std::string, uint64_t> rejected;
  History history;               // sorted by coordinator time
};

}  // namespace flotilla::world
