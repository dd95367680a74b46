#include "synth/verify.h"

#include <gtest/gtest.h>

#include "synth/random_tree.h"
#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"

namespace flotilla::synth {
namespace {

Ruleset RulesetFor(const Target& t, Algorithm a, int smax = 2) {
  SynthOptions o;
  o.algorithm = a;
  o.smax = smax;
  auto s = Synthesize(t, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return s->ruleset;
}

VerifyReport Check(const Ruleset& rs, const Target& t, int modules) {
  auto r = Verify(rs, t, {modules});
  EXPECT_TRUE(r.ok()) << r.status();
  return *r;
}

TEST(VerifyTest, ChainRgsReachesMaximumYieldFromEveryState) {
  const Target t = testing::Named("chain6");
  const VerifyReport r = Check(RulesetFor(t, Algorithm::kRgs), t, 12);
  EXPECT_TRUE(r.ok()) << r.example_deadlock;
  EXPECT_EQ(r.max_yield, 2);
  EXPECT_GT(r.states, 10u);
  EXPECT_TRUE(r.stable_wrong.empty());
  EXPECT_TRUE(r.target_absorbing);
}

TEST(VerifyTest, CrossRgsReachesMaximumYieldFromEveryState) {
  const Target t = testing::Named("cross6");
  const VerifyReport r = Check(RulesetFor(t, Algorithm::kRgs), t, 12);
  EXPECT_TRUE(r.ok()) << r.example_deadlock;
}

TEST(VerifyTest, PrintedCrossReverseRuleDeadlocks) {  // spec 4.2: (5,3) instead of (5,2)
  const Target t = testing::Named("cross6");
  const Ruleset broken = testing::Rules(
      4,
      {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,4) -> (4,1)-(3,1)", "(0,0) (5,2) -> (8,1)-(7,1)",
       "(1,3) (7,2) -> (10,1)-(9,1)"},
      {"(1,1)-(3,2) -> (6,1)-(5,1)", "(2,1)-(10,3) -> (12,1)-(11,1)"},
      {"(1,1)-(2,1) -> (0,0) (0,0)", "(4,1)-(5,4) -> (0,0) (3,1)", "(3,2)-(6,1) -> (2,1)-(1,1)",
       "(7,1)-(8,1) -> (5,3) (0,0)"});
  const VerifyReport r = Check(broken, t, 12);
  EXPECT_TRUE(r.complete);
  EXPECT_GT(r.deadlocked_states, 0u);
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.example_deadlock.empty());
}

TEST(VerifyTest, GsWithoutReverseRulesDeadlocks) {
  const Target t = testing::Named("chain6");
  const VerifyReport r = Check(RulesetFor(t, Algorithm::kGs), t, 12);
  EXPECT_GT(r.deadlocked_states, 0u);  // dimers of distinct labels that never pair up
}

TEST(VerifyTest, MirroredRulesetBuildsStableWrongStructures) {  // spec 7.9.3
  const Target l4 = testing::Named("L4");
  const VerifyReport r = Check(Mirrored(RulesetFor(l4, Algorithm::kRgs)), l4, 8);
  EXPECT_FALSE(r.stable_wrong.empty());  // the J tetromino
  EXPECT_GT(r.deadlocked_states, 0u);
  const VerifyReport own = Check(RulesetFor(l4, Algorithm::kRgs), l4, 8);
  EXPECT_TRUE(own.ok()) << own.example_deadlock;
}

TEST(VerifyTest, AbstractRulesetsCannotBeVerified) {
  const Target t = testing::Named("abs6");
  EXPECT_FALSE(Verify(RulesetFor(t, Algorithm::kRgs), t, {12}).ok());
}

}  // namespace
}  // namespace flotilla::synth

namespace flotilla::synth {
namespace {

TEST(VerifyTest, EveryLatticeTargetUnderRgsAndLinchpin) {
  for (const char* name : {"chain4", "chain6", "cross6", "L4", "L5", "tripod7", "plus9"}) {
    const Target t = testing::Named(name);
    for (Algorithm a : {Algorithm::kRgs, Algorithm::kLinchpin}) {
      // Linchpin on plus9 explores ~2,000 states and takes seconds; RGS covers it.
      if (a == Algorithm::kLinchpin && std::string(name) == "plus9") continue;
      for (int smax : {2, 3}) {
        const VerifyReport r = Check(RulesetFor(t, a, smax), t, 2 * t.size());
        EXPECT_TRUE(r.ok()) << name << " " << NameOf(a) << " smax " << smax << ": " << r.example_deadlock;
      }
    }
  }
}

TEST(VerifyTest, RandomTreesUnderRgs) {
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    const Target t = RandomTree(4 + static_cast<int>(seed % 5), seed);
    for (int smax : {2, 3}) {
      const VerifyReport r = Check(RulesetFor(t, Algorithm::kRgs, smax), t, 2 * t.size());
      EXPECT_TRUE(r.ok()) << t.name() << " smax " << smax << ": " << r.example_deadlock;
    }
  }
}

// Asynchronous updates (updates delivered one at a time, among links
// anywhere): RGS on the chain of 4 lets a dimer link to the end of a
// 4-chain whose update has not arrived, a 6-chain the instant model never
// forms; the shortest trace is the five transitions that do it.
TEST(VerifyTest, AsyncUpdatesLetRgsBuildAChainTooLong) {
  const Target t = testing::Named("chain4");
  const Ruleset rs = RulesetFor(t, Algorithm::kRgs);
  VerifyOptions o{8};
  o.async = true;
  auto r = Verify(rs, t, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->async);
  EXPECT_FALSE(r->ok());
  ASSERT_FALSE(r->wrong_shapes.empty());
  EXPECT_EQ(r->wrong_shapes[0].rfind("6 modules:", 0), 0u) << r->wrong_shapes[0];
  ASSERT_EQ(r->trace.size(), 6u);  // five transitions, then the state reached
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(r->trace[i].rfind("link ", 0), 0u) << r->trace[i];
  EXPECT_NE(r->trace[5].find("6 modules"), std::string::npos) << r->trace[5];
  // The instant model on the same swarm builds no such thing.
  const VerifyReport instant = Check(rs, t, 8);
  EXPECT_TRUE(instant.ok()) << instant.example_deadlock;
  EXPECT_TRUE(instant.trace.empty());
}

// A ruleset without updates (Linchpin) has nothing in flight: the
// asynchronous exploration is the instant one, and safe.
TEST(VerifyTest, AsyncUpdatesChangeNothingWithoutUpdates) {
  for (const char* name : {"chain6", "cross6"}) {
    const Target t = testing::Named(name);
    const Ruleset rs = RulesetFor(t, Algorithm::kLinchpin);
    VerifyOptions o{2 * t.size()};
    const VerifyReport instant = Check(rs, t, o.modules);
    o.async = true;
    auto r = Verify(rs, t, o);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->states, instant.states) << name;
    EXPECT_EQ(r->transitions, instant.transitions) << name;
    EXPECT_TRUE(r->wrong_shapes.empty()) << name;
    EXPECT_TRUE(r->trace.empty()) << name;
    EXPECT_EQ(r->ok(), instant.ok()) << name;
  }
}

// The locked protocol's guarantee (a link or an unlink only between
// components with no update in flight): every shipped RGS ruleset that the
// asynchronous model finds unsafe is safe again, with S_max 2 to 4.
TEST(VerifyTest, TheLockedProtocolMakesAsyncRgsSafe) {
  // (README "Propagation delay" gives more, measured: L4, tripod7.)
  for (const char* name : {"chain4", "chain6", "cross6"}) {
    const Target t = testing::Named(name);
    for (int smax : {2, 3, 4}) {
      const Ruleset rs = RulesetFor(t, Algorithm::kRgs, smax);
      VerifyOptions o{12};
      o.async = true;
      o.locked = true;
      auto r = Verify(rs, t, o);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_TRUE(r->locked);
      EXPECT_TRUE(r->ok()) << name << " S_max " << smax << ": "
                           << (r->wrong_shapes.empty() ? r->example_deadlock : r->wrong_shapes[0]);
      EXPECT_TRUE(r->trace.empty()) << name << " S_max " << smax;
    }
  }
}

// ... and random trees of 4 to 6 modules, with twice their size in modules
// (README "Propagation delay" gives larger ones, measured).
TEST(VerifyTest, TheLockedProtocolMakesAsyncRgsSafeOnRandomTrees) {
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const Target t = RandomTree(4 + static_cast<int>(seed % 3), seed);
    for (int smax : {2, 3}) {
      VerifyOptions o{2 * t.size()};
      o.async = true;
      o.locked = true;
      auto r = Verify(RulesetFor(t, Algorithm::kRgs, smax), t, o);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_TRUE(r->ok()) << t.name() << " S_max " << smax << ": "
                           << (r->wrong_shapes.empty() ? r->example_deadlock : r->wrong_shapes[0]);
    }
  }
}

}  // namespace
}  // namespace flotilla::synth
