// The history of a run at the agent level: every committed rule application
// with its two robots, their labels before and after, and when each half was
// applied; and the checker that replays it through the grammar.
#pragma once

#include <string>
#include <vector>

#include "agent/intervention.h"
#include "synth/ruleset.h"
#include "synth/target.h"

namespace flotilla::world {

enum class AppKind : uint8_t { kLink, kUpdate, kUnlink };

struct Application {
  uint64_t txn = 0;
  AppKind kind = AppKind::kLink;
  uint32_t rule = 0;
  bool swapped = false;       // the coordinator matched lhs[1]
  int robot_c = -1, slot_c = 0;  // coordinator
  int robot_p = -1, slot_p = 0;  // participant (-1: its half never came)
  synth::Label before_c, after_c, before_p, after_p;
  double t_c = -1, t_p = -1;  // simulated seconds of each half (-1: never)
};

// A latch the world released while it was a bond, for a reason other than
// an unlink rule (a robot gave up on a silent peer, or lost its latch).
struct BondLoss {
  double t = 0;
  int robot_a = -1, slot_a = 0, robot_b = -1, slot_b = 0;
};

// A robot that went back to the initial label without a rule, because it
// lost a bond without one (agent/controller.h, OnReleased).
struct LabelReset {
  double t = 0;
  int robot = -1;
};

// A robot the world gave up for dead (its process's liveliness lost): a
// half it never applied is no protocol fault of its peer's.
struct RobotDeath {
  double t = 0;
  int robot = -1;
};

// An intervention as it happened: when, which of the run's schedule
// (its place there), and what (a kill's robots are deaths too).
struct AppliedIntervention {
  double t = 0;
  int index = 0;
  agent::Intervention what;
};

struct History {
  int modules = 0;
  std::vector<Application> applications;  // in order of t_c
  std::vector<BondLoss> losses;           // in order of t
  std::vector<LabelReset> resets;         // in order of t
  std::vector<RobotDeath> deaths;         // in order of t
  std::vector<AppliedIntervention> interventions;  // in order of t
  double end_time_s = 0;                  // when the run ended (0: unknown)
};

struct CheckReport {
  std::vector<std::string> problems;  // one line each
  size_t applications = 0;
  size_t undone_by_reset = 0;  // halves without a peer's that a reset of their robot ended in time
  bool ok() const { return problems.empty(); }
};

// Replays the history from isolated modules: every application must be a
// valid grammar step on the labels both robots held (rule, orientation and
// slots; bonds free for a link, present for an update or unlink); no robot may
// be in two applications at once; and the ends of a bond may not disagree
// (one half applied, the other not) for longer than `max_disagreement_s`.
// A half with no peer half is a problem unless the run ended within
// `max_disagreement_s` of it (the peer's half was still on its way), its
// peer died, or its robot went back to the initial label by a reset within
// `max_disagreement_s` (a transaction in doubt, undone when the world
// released its latch).
CheckReport CheckHistory(const History& h, const synth::Ruleset& rules, double max_disagreement_s);

}  // namespace flotilla::world
