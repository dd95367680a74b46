// What an in-process run (the agent level) shows as it goes: the same
// things the process swarm's robots and world put on the bus, so that a
// run simulated in process can be recorded (`flotilla sim --record`) and
// watched in the same viewer as a swarm of processes. The world hands
// these to the trace as they happen, on the run's thread; a trace only
// takes note (it must not call back into the run).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "agent/controller.h"
#include "synth/label.h"
#include "world/environment.h"

namespace flotilla::world {

inline constexpr int kTraceSlots = 8;  // connectors a robot's state reports

struct TraceRobot {
  int robot = 0;
  synth::Label label;
  uint8_t latched = 0, bonded = 0;          // bit k-1: connector k
  std::array<int, kTraceSlots> peer{};      // the robot across each latched connector, -1 none
  std::array<int, kTraceSlots> peer_slot{};
  bool busy = false;
  uint32_t committed = 0, aborted = 0;
};

// The world's counts, as the process world's status reports them.
struct TraceWorld {
  int alive = 0, yield = 0, max_yield = 0;
  uint64_t encounters = 0, contacts = 0, links = 0, unlinks = 0, wrong_structures = 0, bonds_lost = 0,
           timeout_releases = 0, stale_firings = 0, label_resets = 0, halves = 0;
};

class AgentTrace {
 public:
  virtual ~AgentTrace() = default;
  // A robot's state after an event touched it.
  virtual void OnRobot(double t, const TraceRobot& r) = 0;
  // One robot's half of a rule application (`peer`: across its slot, or -1).
  virtual void OnApplied(double t, int robot, int peer, const agent::Effects::Applied& ap) = 0;
  virtual void OnReset(double t, int robot, synth::Label before) = 0;
  virtual void OnBondLost(double t, int a, int sa, int b, int sb) = 0;
  // Every `every_s` simulated seconds: the world's counts, and the bodies'
  // poses in a spatial world (empty otherwise).
  virtual void OnTick(double t, const TraceWorld& w, const std::vector<Pose>& poses) = 0;
  virtual double every_s() const { return 0.1; }
};

}  // namespace flotilla::world
