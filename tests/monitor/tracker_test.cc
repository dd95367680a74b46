// The monitor's tracker on scripted event streams: sub-assemblies from the
// robots' reports, yield, a cascade's latency, a wrong structure, a split,
// a reset, a lost robot, a late join from statuses alone.
#include "monitor/tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"

namespace flotilla::monitor {
namespace {

// The Lily chain of 4 under RGS (S_max 2):
//   links   0: (0,0) (0,0) -> (1,1)-(2,1)   1: (1,3) (2,3) -> (4,1)-(3,1)
//   updates 2: (1,1)-(3,3) -> (6,1)-(5,1)   3: (2,1)-(4,3) -> (8,1)-(7,1)
// Slot k of a module faces (k-1) x 90 degrees: 1 east, 2 north, 3 west, 4 south.
class TrackerTest : public ::testing::Test {
 protected:
  TrackerTest() : target_(synth::testing::Named("chain4")), rules_(Synthesize()) {}

  synth::Ruleset Synthesize() {
    auto s = synth::Synthesize(target_, synth::SynthOptions{});
    EXPECT_TRUE(s.ok());
    return s->ruleset;
  }

  // Robot r as it reports itself: its label and its bonds {slot: (peer, peer slot)}.
  RobotObs Status(int r, synth::Label l, const std::map<int, std::pair<int, int>>& bonds, double t) {
    RobotObs s;
    s.robot = r;
    s.label = l;
    s.peer.fill(-1);
    for (const auto& [slot, p] : bonds) {
      s.bonded |= static_cast<uint8_t>(1u << (slot - 1));
      s.latched |= static_cast<uint8_t>(1u << (slot - 1));
      s.peer[slot - 1] = p.first;
      s.peer_slot[slot - 1] = p.second;
    }
    s.t = t;
    s.seq = ++seq_[r];
    return s;
  }

  // One robot's half of a rule application.
  static RuleObs Half(int robot, int peer, int kind, uint32_t rule, uint64_t txn, bool coordinator, synth::Label before,
                      synth::Label after, double t, double wall) {
    RuleObs e;
    e.robot = robot;
    e.peer = peer;
    e.kind = kind;
    e.rule = rule;
    e.txn = txn;
    e.coordinator = coordinator;
    e.before = before;
    e.after = after;
    e.t = t;
    e.wall_s = wall;
    return e;
  }

  // Robots a and b link by rule `rule` (a coordinates) over a's slot sa and b's slot sb.
  void Link(Tracker& k, int a, int sa, synth::Label la, int b, int sb, synth::Label lb, uint32_t rule, uint64_t txn,
            double t) {
    k.OnRuleEvent(Half(a, b, 0, rule, txn, true, {}, la, t, t / 100));
    k.OnRuleEvent(Half(b, a, 0, rule, txn, false, {}, lb, t, t / 100));
    bonds_[a][sa] = {b, sb};
    bonds_[b][sb] = {a, sa};
    labels_[a] = la;
    labels_[b] = lb;
    k.OnRobotStatus(Status(a, la, bonds_[a], t));
    k.OnRobotStatus(Status(b, lb, bonds_[b], t));
    k.Settle();
  }

  void Update(Tracker& k, int c, synth::Label lc, int p, synth::Label lp, uint32_t rule, uint64_t txn, double t) {
    k.OnRuleEvent(Half(c, p, 1, rule, txn, true, labels_[c], lc, t, t / 100));
    k.OnRuleEvent(Half(p, c, 1, rule, txn, false, labels_[p], lp, t, t / 100));
    labels_[c] = lc;
    labels_[p] = lp;
    k.OnRobotStatus(Status(c, lc, bonds_[c], t));
    k.OnRobotStatus(Status(p, lp, bonds_[p], t));
    k.Settle();
  }

  // Robots 0..3 assemble the chain 2-3-0-1 as RGS does it.
  void BuildChain(Tracker& k) {
    for (int r = 0; r < k.modules(); ++r) k.OnRobotStatus(Status(r, {}, {}, 0));
    Link(k, 0, 1, {1, 1}, 1, 3, {2, 3}, 0, 101, 1.0);
    Link(k, 2, 1, {1, 1}, 3, 3, {2, 3}, 0, 102, 2.0);
    EXPECT_EQ(k.assemblies().component_count(), k.modules() - 2);
    EXPECT_EQ(k.yield(), 0);
    // The dimers' links need no update: their cascades end at once.
    EXPECT_EQ(k.cascades().no_update, 2u);
    Link(k, 0, 3, {4, 3}, 3, 1, {3, 1}, 1, 103, 10.0);
    EXPECT_EQ(k.yield(), 1);  // the shape is the target's; its labels are still travelling
    EXPECT_EQ(k.cascades().done, 2u);
    Update(k, 2, {6, 1}, 3, {5, 3}, 2, 104, 12.0);
    EXPECT_EQ(k.cascades().done, 2u) << "one update is still due";
    Update(k, 1, {8, 3}, 0, {7, 1}, 3, 105, 15.0);
  }

  synth::Target target_;
  synth::Ruleset rules_;
  std::map<int, uint64_t> seq_;
  std::map<int, std::map<int, std::pair<int, int>>> bonds_;
  std::map<int, synth::Label> labels_;
};

TEST_F(TrackerTest, BuildsTheSubAssembliesAndTimesTheCascade) {
  Tracker k(rules_, target_, 6);
  BuildChain(k);
  EXPECT_EQ(k.yield(), 1);
  EXPECT_EQ(k.assemblies().component_size(k.assemblies().component(0)), 4);
  EXPECT_EQ(k.AssemblyKey(1), 0);
  EXPECT_EQ(k.AssemblyKey(4), 4);
  EXPECT_EQ(k.counts().links, 3u);
  EXPECT_EQ(k.counts().updates, 2u);
  EXPECT_EQ(k.counts().bonds_formed, 3u);
  EXPECT_EQ(k.rule_firings()[0], 2u);
  EXPECT_EQ(k.rule_firings()[1], 1u);
  // The third link's cascade: its last update came 5 s (0.05 s wall) after it.
  EXPECT_EQ(k.cascades().done, 3u);
  EXPECT_EQ(k.propagation_sim().total(), 3u);
  EXPECT_EQ(k.propagation_sim().count(0), 2u);  // the two dimers: nothing to propagate
  EXPECT_DOUBLE_EQ(k.propagation_sim().max(), 5.0);
  EXPECT_NEAR(k.propagation_wall().max(), 0.05, 1e-9);
  ASSERT_FALSE(k.yield_timeline().empty());
  EXPECT_EQ(k.yield_timeline().back(), (std::pair<double, int>(10.0, 1)));
  EXPECT_TRUE(k.faults().empty());
}

TEST_F(TrackerTest, AWrongStructureASplitAResetAndALostRobotAreFaultsOrCounts) {
  Tracker k(rules_, target_, 6);
  BuildChain(k);
  // Robots 4 and 5 make a dimer, and 5's south side bonds to robot 1's
  // north side: six modules, more than the target's four.
  Link(k, 4, 1, {1, 1}, 5, 3, {2, 3}, 0, 201, 20.0);
  bonds_[5][4] = {1, 2};
  bonds_[1][2] = {5, 4};
  k.OnRobotStatus(Status(5, {2, 3}, bonds_[5], 21.0));
  k.OnRobotStatus(Status(1, {8, 3}, bonds_[1], 21.0));
  ASSERT_EQ(k.faults().size(), 1u);
  EXPECT_EQ(k.faults()[0].kind, FaultKind::kWrongStructure);
  EXPECT_EQ(k.faults()[0].robots.size(), 6u);
  EXPECT_EQ(k.yield(), 0);
  // Robot 1 lets go of robot 5: the structure splits back.
  bonds_[1].erase(2);
  k.OnRobotStatus(Status(1, {8, 3}, bonds_[1], 22.0));
  EXPECT_EQ(k.yield(), 1);
  EXPECT_EQ(k.assemblies().component_size(k.assemblies().component(5)), 2);
  EXPECT_EQ(k.counts().bonds_broken, 1u);
  // Robot 4 reports a label reset.
  RuleObs reset;
  reset.robot = 4;
  reset.kind = kResetKind;
  reset.t = 23.0;
  k.OnRuleEvent(reset);
  EXPECT_EQ(k.faults().back().kind, FaultKind::kLabelReset);
  EXPECT_EQ(k.robots()[4].label, synth::Label{});
  // Robot 1's process dies: its bond goes, and with it the target.
  k.OnRobotLost(1, 24.0);
  EXPECT_EQ(k.faults().back().kind, FaultKind::kRobotLost);
  EXPECT_TRUE(k.robots()[1].lost);
  EXPECT_EQ(k.yield(), 0);
  EXPECT_EQ(k.assemblies().partner(0, 1), -1);
  // A status from it again: it is back.
  k.OnRobotStatus(Status(1, {}, {}, 25.0));
  EXPECT_EQ(k.faults().back().kind, FaultKind::kRobotBack);
  EXPECT_FALSE(k.robots()[1].lost);
  EXPECT_EQ(k.fault_count(), 4u);
}

// Once the world has said the run ended, the robots' processes leave: that
// is the run's end, not a loss. The structures, labels and yield stand.
TEST_F(TrackerTest, RobotsLeavingAfterTheRunsEndKeepWhatTheyBuilt) {
  Tracker k(rules_, target_, 6);
  BuildChain(k);
  WorldObs w;
  w.run_id = 7;
  w.alive = 6;
  w.state = 1;
  w.t = 16;
  k.OnWorldStatus(w);
  w.state = 2;  // stopped: the target yield reached
  w.reason = 1;
  k.OnWorldStatus(w);
  ASSERT_TRUE(k.run_ended());
  const uint64_t faults = k.fault_count(), broken = k.counts().bonds_broken;
  for (int r = 0; r < 6; ++r) k.OnRobotLost(r, 17.0);
  // The monitor hands on each robot's last state marked as its end too.
  RobotObs last = Status(2, labels_[2], bonds_[2], 17.0);
  last.seq = seq_[2];  // the status it last wrote, again
  last.ended = true;
  k.OnRobotStatus(last);
  k.Settle();
  EXPECT_EQ(k.yield(), 1);
  EXPECT_EQ(k.max_yield(), 1);
  EXPECT_EQ(k.fault_count(), faults);
  EXPECT_EQ(k.counts().lost, 0u);
  EXPECT_EQ(k.counts().bonds_broken, broken);
  EXPECT_EQ(k.assemblies().partner(0, 1), 1);
  EXPECT_EQ(k.robots()[1].label, (synth::Label{8, 3}));
  for (int r = 0; r < 6; ++r) {
    EXPECT_TRUE(k.robots()[r].ended) << r;
    EXPECT_FALSE(k.robots()[r].lost) << r;
  }
  ASSERT_FALSE(k.yield_timeline().empty());
  EXPECT_EQ(k.yield_timeline().back().second, 1) << "the yield plot ends where the run did";
}

// A monitor replaying a recording (or joining late) may hear a robot's end
// first: the status marked ended is its state, and it has ended.
TEST_F(TrackerTest, AnEndedStatusHeardFirstIsTheRobotsLastState) {
  Tracker live(rules_, target_, 6);
  BuildChain(live);
  Tracker late(rules_, target_, 6);
  for (int r = 0; r < 6; ++r) {
    RobotObs s = Status(r, labels_[r], bonds_[r], 20.0);
    s.ended = true;
    late.OnRobotStatus(s);
  }
  late.Settle();
  EXPECT_EQ(late.yield(), 1);
  EXPECT_TRUE(late.robots()[3].ended);
  EXPECT_TRUE(late.faults().empty());
}

TEST_F(TrackerTest, AHalfClaimedBondIsNotABondAndAStaleStatusIsIgnored) {
  Tracker k(rules_, target_, 4);
  k.OnRobotStatus(Status(0, {1, 1}, {{1, {1, 3}}}, 1.0));
  EXPECT_EQ(k.assemblies().partner(0, 1), -1) << "robot 1 has not claimed it";
  k.OnRobotStatus(Status(1, {2, 3}, {{3, {0, 1}}}, 1.0));
  EXPECT_EQ(k.assemblies().partner(0, 1), 1);
  // An older status (lower sequence number) changes nothing.
  RobotObs old = Status(1, {}, {}, 0.5);
  old.seq = 1;
  k.OnRobotStatus(old);
  EXPECT_EQ(k.assemblies().partner(0, 1), 1);
  // Claims that cannot be: a robot bonded to itself, or beyond the swarm.
  k.OnRobotStatus(Status(2, {}, {{1, {2, 3}}, {2, {99, 1}}}, 2.0));
  EXPECT_EQ(k.assemblies().partner(2, 1), -1);
  EXPECT_EQ(k.assemblies().partner(2, 2), -1);
}

TEST_F(TrackerTest, ALateJoinerRebuildsTheAssembliesFromTheLatestStatuses) {
  Tracker live(rules_, target_, 6);
  BuildChain(live);
  // A monitor that joins now sees only each robot's latest status, in any order.
  Tracker late(rules_, target_, 6);
  for (int r : {3, 5, 1, 4, 0, 2}) late.OnRobotStatus(Status(r, labels_[r], bonds_[r], 30.0));
  late.Settle();
  EXPECT_EQ(late.yield(), live.yield());
  EXPECT_EQ(late.assemblies().component_count(), live.assemblies().component_count());
  for (int r = 0; r < 6; ++r) {
    EXPECT_EQ(late.AssemblyKey(r), live.AssemblyKey(r)) << r;
    EXPECT_EQ(late.robots()[r].label, live.robots()[r].label) << r;
  }
  EXPECT_EQ(late.counts().links, 0u) << "what happened before it joined is not counted";
}

TEST_F(TrackerTest, WorldCountsThatRiseAreFaults) {
  Tracker k(rules_, target_, 4);
  WorldObs w;
  w.run_id = 7;
  w.alive = 4;
  k.OnWorldStatus(w);
  w.stale_firings = 2;
  w.t = 5;
  k.OnWorldStatus(w);
  ASSERT_EQ(k.faults().size(), 1u);
  EXPECT_EQ(k.faults()[0].kind, FaultKind::kStaleFiring);
  EXPECT_NE(k.faults()[0].detail.find("2 x"), std::string::npos) << k.faults()[0].detail;
  // A huge jump (a hostile sample) is still one entry.
  w.stale_firings = UINT64_MAX;
  k.OnWorldStatus(w);
  EXPECT_EQ(k.faults().size(), 2u);
  // A bond lost, as the world reports it (a rule event of kind 4).
  RuleObs loss;
  loss.robot = 1;
  loss.peer = 2;
  loss.kind = kBondLostKind;
  loss.slot = 3;
  loss.before = {0, 1};
  k.OnRuleEvent(loss);
  ASSERT_EQ(k.faults().size(), 3u);
  EXPECT_EQ(k.faults().back().kind, FaultKind::kBondLost);
  EXPECT_EQ(k.faults().back().robots, (std::vector<int>{1, 2}));
  EXPECT_EQ(k.max_yield(), 1);
}

}  // namespace
}  // namespace flotilla::monitor
