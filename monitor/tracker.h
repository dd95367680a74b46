// The monitor's account of a running swarm, built from what the robots and
// the world report (plain observations: the DDS adapter decodes them; the
// tracker knows nothing of DDS or of the web). It keeps:
//  - every robot as it last reported itself (label, latched and bonded
//    connectors with their peers, busy, counters), its pose, alive or lost;
//  - the sub-assemblies as they stand: a bond is counted when both of its
//    robots report it (so a late-joining monitor rebuilds them from the
//    robots' latest statuses alone), with their layouts, shapes and yield;
//  - the yield over simulated time, counts of every kind of event and each
//    rule's firings, and faults as they happen;
//  - propagation: for every link event, how long (simulated and wall) until
//    the last update of its cascade was applied. A cascade ends when no
//    update rule is due anywhere in the sub-assembly the link made.
// Not thread-safe: the monitor serializes calls.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "flotilla.pb.h"
#include "monitor/histogram.h"
#include "synth/label.h"
#include "synth/ruleset.h"
#include "synth/target.h"
#include "world/assemblies.h"

namespace flotilla::monitor {

inline constexpr int kMaxSlots = 8;  // connectors a robot reports (bus::kMaxConnectors)

// A robot's status as it published it.
struct RobotObs {
  int robot = 0;
  synth::Label label;
  uint8_t latched = 0, bonded = 0;  // bit k-1: connector k
  std::array<int, kMaxSlots> peer{};       // -1: none
  std::array<int, kMaxSlots> peer_slot{};  // 1..N
  bool busy = false;
  uint32_t committed = 0, aborted = 0;
  double t = 0;         // simulated seconds
  uint64_t seq = 0;
  uint32_t bus_hop_us = 0;
  bool ended = false;   // its last state, as its process left after the run's end
};

// One robot's half of a rule application, or (kind 3) its label reset.
struct RuleObs {
  int robot = 0;
  uint64_t txn = 0;
  int kind = 0;  // 0 link, 1 update, 2 unlink, 3 reset
  uint32_t rule = 0;
  bool coordinator = false;
  int slot = 0;
  int peer = -1;
  synth::Label before, after;
  double t = 0;       // simulated seconds
  double wall_s = 0;  // when the monitor heard it (its own clock)
};
inline constexpr int kResetKind = 3;
inline constexpr int kBondLostKind = 4;  // from the world: `slot` of `robot` and `before.n` of `peer`

// The world's account (its counters are the run's own).
struct WorldObs {
  uint32_t run_id = 0;
  int state = 0;  // 0 waiting, 1 running, 2 stopped, 3 paused
  int reason = 0;
  double t = 0, real_time_factor = 0;
  int expected = 0, discovered = 0, alive = 0, yield = 0, max_yield = 0;
  uint64_t encounters = 0, contacts = 0, links = 0, unlinks = 0, wrong_structures = 0, bonds_lost = 0,
           timeout_releases = 0, stale_firings = 0, label_resets = 0, halves = 0;
};

struct RobotView {
  bool seen = false;   // a status came
  bool lost = false;   // its liveliness was lost (the process died)
  bool ended = false;  // its process left after the run had ended (not a fault)
  synth::Label label;
  double label_t = -1;  // simulated time of the label
  uint8_t latched = 0, bonded = 0;
  std::array<int, kMaxSlots> peer{};
  std::array<int, kMaxSlots> peer_slot{};
  bool busy = false;
  uint32_t committed = 0, aborted = 0;
  uint64_t seq = 0;
  uint32_t bus_hop_us = 0;
  bool has_pose = false;
  double x = 0, y = 0, yaw = 0;  // metres, radians
};

// What happened to a run: its faults, and the interventions of its schedule
// (listed with them, in time order, for the timeline and "next" in a replay).
enum class FaultKind : uint8_t {
  kWrongStructure,
  kStaleFiring,
  kLabelReset,
  kRobotLost,
  kRobotBack,
  kBondLost,
  kIntervention,
};
const char* FaultName(FaultKind k);

struct Fault {
  uint64_t index = 0;  // counts every fault from 0
  double t = 0;        // simulated seconds
  FaultKind kind = FaultKind::kWrongStructure;
  std::vector<int> robots;  // those involved, if known
  std::string detail;
};

struct Counts {
  uint64_t links = 0, unlinks = 0, updates = 0, resets = 0, halves = 0;  // from rule events (coordinator halves)
  uint64_t bonds_formed = 0, bonds_broken = 0;  // as the robots reported them
  uint64_t inconsistent = 0;  // bonds both robots claim that cannot be placed (overlap, cycle)
  uint64_t wrong_structures = 0, lost = 0;
};

// How a cascade ended.
struct CascadeCounts {
  uint64_t open = 0, done = 0, no_update = 0, superseded = 0;
};

class Tracker {
 public:
  Tracker(const synth::Ruleset& rules, const synth::Target& target, int modules);

  // Events in, in the order the monitor heard them.
  void OnRobotStatus(const RobotObs& s);
  // A robot's process is gone. Before the run's end that is a fault (its
  // bonds end with it); once the world has said the run ended it is the
  // run's orderly end, and what the robot last said stands.
  void OnRobotLost(int robot, double t);
  void OnRuleEvent(const RuleObs& e);
  void OnPoses(int first, std::span<const double> x, std::span<const double> y, std::span<const double> yaw);
  void OnWorldStatus(const WorldObs& w);
  // The world carried out an intervention (docs/interventions.md).
  void OnIntervention(double t, const std::string& description);
  // Ends the cascades whose updates are done; the monitor calls it after
  // each batch of events (a cascade's end needs its bond and labels seen).
  void Settle();

  // Counts and histories to a snapshot, and back (a replay that seeks:
  // the robots' statuses from the snapshot first, then this).
  void Save(pb::TrackerState* out) const;
  void Restore(const pb::TrackerState& in);

  int modules() const { return static_cast<int>(robots_.size()); }
  const synth::Ruleset& rules() const { return rules_; }
  const synth::Target& target() const { return target_; }
  const std::vector<RobotView>& robots() const { return robots_; }
  const world::Assemblies& assemblies() const { return as_; }
  // The sub-assembly's colour key: its lowest robot id (stable while it grows).
  int AssemblyKey(int robot) const;
  int yield() const { return as_.yield(); }
  // Robots alive (seen, not lost) over the target's size.
  int max_yield() const;
  // (simulated time, yield) at every change, from when the monitor joined.
  const std::vector<std::pair<double, int>>& yield_timeline() const { return timeline_; }
  const Counts& counts() const { return counts_; }
  const std::vector<uint64_t>& rule_firings() const { return firings_; }  // by rule index
  const std::deque<Fault>& faults() const { return faults_; }            // the newest kMaxFaults
  uint64_t fault_count() const { return next_fault_; }
  const CascadeCounts& cascades() const { return cascade_counts_; }
  const Histogram& propagation_sim() const { return prop_sim_; }
  const Histogram& propagation_wall() const { return prop_wall_; }
  const Histogram& bus_hop() const { return hop_; }
  const WorldObs& world() const { return world_; }
  // The world has said the run is over (stopped, for whatever reason).
  bool run_ended() const { return world_seen_ && world_.state == 2; }
  double now() const { return now_; }  // the latest simulated time heard
  // Bumped whenever anything the tables show changes (cheap change test).
  uint64_t version() const { return version_; }
  uint64_t layout_version() const { return layout_version_; }  // sub-assemblies

  static constexpr size_t kMaxFaults = 1000;
  static constexpr size_t kMaxOpenCascades = 100000;  // beyond: the oldest are given up (counted cut short)

 private:
  struct Cascade {
    double t0 = 0, wall0 = 0;  // the link
    double t_last = -1, wall_last = -1;  // its last update so far
    int a = -1, b = -1;        // the link's two robots
    uint64_t updates = 0;
  };
  void Reconcile(int robot, double t);
  void SetLabel(int robot, synth::Label l, double t);
  void AddFault(double t, FaultKind k, std::vector<int> robots, std::string detail);
  void NoteYield(double t);
  void Touch(double t) { now_ = std::max(now_, t); }
  void EndCascadesOf(int robot);  // its sub-assembly changed shape under a cascade

  const synth::Ruleset& rules_;
  const synth::Target& target_;
  std::vector<RobotView> robots_;
  world::Assemblies as_;
  std::vector<std::pair<double, int>> timeline_;
  Counts counts_;
  std::vector<uint64_t> firings_;
  std::deque<Fault> faults_;
  uint64_t next_fault_ = 0;
  WorldObs world_;
  bool world_seen_ = false;
  double now_ = 0;
  uint64_t version_ = 0, layout_version_ = 0;
  // Cascades by link transaction, and which cascade last set each robot's label.
  std::unordered_map<uint64_t, Cascade> open_;
  std::vector<uint64_t> cause_;  // 0: none
  CascadeCounts cascade_counts_;
  Histogram prop_sim_, prop_wall_, hop_;
};

}  // namespace flotilla::monitor
