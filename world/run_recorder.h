// What a world records of the rule applications robots report: the history
// (both halves of each application paired by transaction), the labels each
// robot holds, the bonds lost, and stale-label firings (a link rule fired
// while an update was still due in one of the two sub-assemblies). Shared by
// the in-process agent level and flotilla-world, which learn of halves in
// different ways (effects, rule-event topic).
#pragma once

#include <unordered_map>
#include <vector>

#include "agent/controller.h"
#include "synth/ruleset.h"
#include "world/assemblies.h"
#include "world/history.h"

namespace flotilla::world {

class RunRecorder {
 public:
  RunRecorder(const synth::Ruleset& rules, int modules, bool record_history);

  // `robot` applied a half at simulated time t; `peer` is the robot across
  // the slot (-1 if unknown), `as` the bonds as they are now.
  void OnApplied(int robot, int peer, const agent::Effects::Applied& half, double t, const Assemblies& as);
  // A bond was released other than by an unlink rule.
  void OnBondLost(double t, int a, int sa, int b, int sb);
  // `robot` went back to the initial label (it lost a bond without a rule).
  void OnReset(double t, int robot);
  // `robot` was given up for dead at simulated time t.
  void OnDeath(double t, int robot);
  // Intervention `index` of the run's schedule happened at simulated time t.
  void OnIntervention(double t, int index, const agent::Intervention& what);

  synth::Label label(int robot) const { return labels_[robot]; }
  uint64_t stale_firings() const { return stale_firings_; }
  uint64_t bonds_lost() const { return bonds_lost_; }
  uint64_t resets() const { return resets_; }
  uint64_t halves() const { return halves_; }
  // The history so far (moves it out).
  History TakeHistory();

 private:
  bool UpdateDue(int m, synth::Label as, const Assemblies& a) const;
  static void Fill(Application& a, int robot, const agent::Effects::Applied& ap, double t);

  const synth::Ruleset& rules_;
  const int n_;
  const int modules_;
  const bool record_;
  std::vector<synth::Label> labels_;
  std::vector<Application> history_;
  std::vector<BondLoss> losses_;
  std::vector<LabelReset> resets_list_;
  std::vector<RobotDeath> deaths_;
  std::vector<AppliedIntervention> interventions_;
  std::unordered_map<uint64_t, size_t> txn_index_;
  uint64_t stale_firings_ = 0, bonds_lost_ = 0, resets_ = 0, halves_ = 0;
};

}  // namespace flotilla::world
