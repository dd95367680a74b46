// The world's latch table and the run recorder, shared by the in-process
// agent level and flotilla-world.
#include "world/latch_table.h"

#include <gtest/gtest.h>

#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"
#include "world/history.h"
#include "world/run_recorder.h"

namespace flotilla::world {
namespace {

TEST(LatchTableTest, AContactBecomesABondWhenBothRobotsKeepIt) {
  const synth::Target t = synth::testing::Named("chain6");
  LatchTable table(t, 6);
  ASSERT_TRUE(table.CanOpen(0, 1, 1, 3));
  const uint64_t id = table.Open(0, 1, 1, 3);
  EXPECT_NE(id, 0u);
  // Both sub-assemblies wait on this contact: no other contact for them.
  EXPECT_TRUE(table.reserved(0));
  EXPECT_TRUE(table.reserved(1));
  EXPECT_FALSE(table.CanOpen(0, 2, 2, 4));
  EXPECT_TRUE(table.CanOpen(2, 1, 3, 3));
  EXPECT_EQ(table.Keep(0, 1, id), LatchTable::KeepResult::kWaiting);
  EXPECT_EQ(table.Keep(0, 1, id + 1), LatchTable::KeepResult::kNoLatch);  // another contact's word
  EXPECT_EQ(table.Keep(1, 3, id), LatchTable::KeepResult::kBonded);
  EXPECT_EQ(table.links(), 1u);
  EXPECT_FALSE(table.reserved(0));
  EXPECT_EQ(table.assemblies().partner(0, 1), 1);
  // Now one sub-assembly: no contact inside it.
  EXPECT_FALSE(table.CanOpen(0, 3, 1, 1));
  const auto released = table.Release(id);
  ASSERT_TRUE(released.has_value());
  EXPECT_TRUE(released->bonded);
  EXPECT_EQ(table.unlinks(), 1u);
  EXPECT_EQ(table.assemblies().partner(0, 1), -1);
  EXPECT_EQ(table.At(0, 1), nullptr);
  EXPECT_FALSE(table.Release(id).has_value());
}

TEST(LatchTableTest, ADeadRobotLosesEveryLatchAndMeetsNoOneAgain) {
  const synth::Target t = synth::testing::Named("chain6");
  LatchTable table(t, 4);
  const uint64_t a = table.Open(0, 1, 1, 3);
  table.Keep(0, 1, a);
  table.Keep(1, 3, a);
  const uint64_t b = table.Open(1, 1, 2, 3);  // a contact, not yet a bond
  const std::vector<LatchTable::Latch> gone = table.Kill(1);
  ASSERT_EQ(gone.size(), 2u);
  EXPECT_TRUE(gone[0].id == a || gone[1].id == a);
  EXPECT_TRUE(gone[0].id == b || gone[1].id == b);
  EXPECT_FALSE(table.alive(1));
  EXPECT_EQ(table.alive_count(), 3);
  EXPECT_FALSE(table.reserved(2));
  EXPECT_FALSE(table.CanOpen(1, 2, 3, 4));
  EXPECT_TRUE(table.CanOpen(0, 1, 2, 3));
  EXPECT_TRUE(table.Kill(1).empty());  // once
}

// Over a bus the participant's half can reach the world before the
// coordinator's; the recorder pairs them by transaction all the same.
TEST(RunRecorderTest, PairsHalvesWhicheverComesFirst) {
  const synth::Target t = synth::testing::Named("chain6");
  synth::SynthOptions o;
  const synth::Ruleset rs = synth::Synthesize(t, o)->ruleset;
  LatchTable table(t, 2);
  // The chain's first link rule: (0,0) (0,0) -> ...
  const auto m = rs.Find(synth::RuleKind::kLink, {0, 0}, {0, 0});
  ASSERT_FALSE(m.empty());
  const synth::Rule& r = rs.rule(m[0].rule);
  agent::Effects::Applied c{7, agent::TxnKind::kLink, m[0].rule, m[0].swapped, true, 1, {0, 0},
                            synth::WriteBack(r.rhs[m[0].swapped ? 1 : 0], 1, 4)};
  agent::Effects::Applied p{7, agent::TxnKind::kLink, m[0].rule, m[0].swapped, false, 3, {0, 0},
                            synth::WriteBack(r.rhs[m[0].swapped ? 0 : 1], 3, 4)};
  RunRecorder rec(rs, 2, true);
  rec.OnApplied(1, 0, p, 1.25, table.assemblies());
  rec.OnApplied(0, 1, c, 1.0, table.assemblies());
  History h = rec.TakeHistory();
  ASSERT_EQ(h.applications.size(), 1u);
  EXPECT_EQ(h.applications[0].robot_c, 0);
  EXPECT_EQ(h.applications[0].robot_p, 1);
  EXPECT_DOUBLE_EQ(h.applications[0].t_c, 1.0);
  EXPECT_DOUBLE_EQ(h.applications[0].t_p, 1.25);
  EXPECT_TRUE(CheckHistory(h, rs, 10).ok());

  // A half whose peer never came is a problem, unless the run ended while
  // the peer's half could still have been on its way.
  RunRecorder lone(rs, 2, true);
  lone.OnApplied(0, 1, c, 100.0, table.assemblies());
  History l = lone.TakeHistory();
  EXPECT_FALSE(CheckHistory(l, rs, 10).ok());
  l.end_time_s = 105;
  EXPECT_TRUE(CheckHistory(l, rs, 10).ok());
  l.end_time_s = 200;
  EXPECT_FALSE(CheckHistory(l, rs, 10).ok());
}

}  // namespace
}  // namespace flotilla::world
