// The history checker (world/history.h) on hand-made histories: a half
// whose peer never applied its own is a fault, unless that peer died; a
// robot's reset ends every bond it held.
#include "world/history.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"

namespace flotilla::world {
namespace {

// chain6's ruleset, and its first link rule applied at 10 s by robot 1
// alone (its peer's half missing).
struct LoneHalf {
  synth::Ruleset rules;
  size_t link = 0;
  Application a;
};

LoneHalf MakeLoneHalf() {
  LoneHalf x;
  auto s = synth::Synthesize(synth::testing::Named("chain6"), synth::SynthOptions{});
  EXPECT_TRUE(s.ok());
  if (!s.ok()) return x;
  x.rules = s->ruleset;
  while (x.link < x.rules.rules().size() && x.rules.rule(x.link).kind != synth::RuleKind::kLink) ++x.link;
  EXPECT_LT(x.link, x.rules.rules().size());
  x.a.txn = 1;
  x.a.kind = AppKind::kLink;
  x.a.rule = static_cast<uint32_t>(x.link);
  x.a.robot_c = 1;
  x.a.slot_c = 1;
  x.a.t_c = 10;
  x.a.after_c = synth::WriteBack(x.rules.rule(x.link).rhs[0], 1, x.rules.connectors());
  return x;
}

TEST(HistoryTest, AHalfWhosePeerDiedIsNoFaultButOneWhosePeerLivesIs) {
  const LoneHalf x = MakeLoneHalf();
  const synth::Ruleset& rs = x.rules;
  History h;
  h.modules = 4;
  h.applications = {x.a};
  EXPECT_EQ(CheckHistory(h, rs, 1.0).problems.size(), 1u);
  h.deaths = {{12.0, 3}};  // a robot died after it: the peer that never answered
  EXPECT_TRUE(CheckHistory(h, rs, 1.0).problems.empty());
  h.deaths = {{2.0, 3}};   // one that died long before cannot have been the peer
  EXPECT_EQ(CheckHistory(h, rs, 1.0).problems.size(), 1u);
}

// A transaction in doubt: robot 1 applied its half, its peer never did,
// and the world's latch timeout took the bond, so robot 1 reset. Undone
// within the bound, the disagreement is the protocol's recovery; undone
// later, or not at all, it is a fault.
TEST(HistoryTest, AHalfUndoneByItsRobotsResetInTimeIsNoFault) {
  const LoneHalf x = MakeLoneHalf();
  const synth::Ruleset& rs = x.rules;
  const size_t link = x.link;
  const Application& a = x.a;
  History h;
  h.modules = 4;
  h.applications = {a};
  h.resets = {{15.0, 1}};
  CheckReport rep = CheckHistory(h, rs, 10.0);
  EXPECT_TRUE(rep.problems.empty());
  EXPECT_EQ(rep.undone_by_reset, 1u);
  EXPECT_EQ(CheckHistory(h, rs, 2.0).problems.size(), 1u);  // undone too late
  h.resets = {{15.0, 2}};                                    // another robot's reset
  EXPECT_EQ(CheckHistory(h, rs, 10.0).problems.size(), 1u);
  // After the reset robot 1 holds the initial label again: a second link
  // from there is a valid step.
  Application b = a;
  b.txn = 2;
  b.robot_p = 2;
  b.slot_p = 1;
  b.t_c = 20;
  b.t_p = 20.5;
  b.swapped = false;
  b.after_p = synth::WriteBack(rs.rule(link).rhs[1], 1, rs.connectors());
  h.resets = {{15.0, 1}};
  h.applications = {a, b};
  rep = CheckHistory(h, rs, 10.0);
  EXPECT_TRUE(rep.problems.empty()) << rep.problems.front();
}

// Both halves applied, but the world's latch timeout came before both
// keeps reached it: the latch was never bonded in the world's table, so
// no bond loss is recorded, and both robots lost the bond they held and
// reset. Their resets end the bond: a link from robot 1's connector again
// is a valid step; without them it is a link on a bonded connector.
TEST(HistoryTest, ARobotsResetEndsEveryBondItHeld) {
  const LoneHalf x = MakeLoneHalf();
  const synth::Ruleset& rs = x.rules;
  Application first = x.a;
  first.robot_p = 2;
  first.slot_p = 1;
  first.t_p = 10.5;
  first.after_p = synth::WriteBack(rs.rule(x.link).rhs[1], 1, rs.connectors());
  Application again = first;
  again.txn = 2;
  again.robot_p = 3;
  again.t_c = 20;
  again.t_p = 20.5;
  History h;
  h.modules = 4;
  h.applications = {first, again};
  const CheckReport without = CheckHistory(h, rs, 10.0);
  EXPECT_TRUE(std::any_of(without.problems.begin(), without.problems.end(),
                          [](const std::string& p) { return p.find("already bonded") != std::string::npos; }));
  h.resets = {{15.0, 1}, {15.2, 2}};
  const CheckReport with = CheckHistory(h, rs, 10.0);
  EXPECT_TRUE(with.problems.empty()) << with.problems.front();
  // Robot 2's reset alone frees robot 1's end too, but robot 1 still holds
  // the link's label: the second link does not apply to it.
  h.resets = {{15.2, 2}};
  const CheckReport one = CheckHistory(h, rs, 10.0);
  EXPECT_FALSE(one.problems.empty());
  for (const std::string& p : one.problems) EXPECT_EQ(p.find("already bonded"), std::string::npos) << p;
}

}  // namespace
}  // namespace flotilla::world
