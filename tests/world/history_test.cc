// The history checker (world/history.h) on hand-made histories: a half
// whose peer never applied its own is a fault, unless that peer died.
#include "world/history.h"

#include <gtest/gtest.h>

#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"

namespace flotilla::world {
namespace {

TEST(HistoryTest, AHalfWhosePeerDiedIsNoFaultButOneWhosePeerLivesIs) {
  const synth::Target t = synth::testing::Named("chain6");
  synth::SynthOptions o;
  auto s = synth::Synthesize(t, o);
  ASSERT_TRUE(s.ok());
  const synth::Ruleset& rs = s->ruleset;
  // The first link rule, applied by robot 1 alone (its peer's half missing).
  size_t link = 0;
  while (link < rs.rules().size() && rs.rule(link).kind != synth::RuleKind::kLink) ++link;
  ASSERT_LT(link, rs.rules().size());
  Application a;
  a.txn = 1;
  a.kind = AppKind::kLink;
  a.rule = static_cast<uint32_t>(link);
  a.robot_c = 1;
  a.slot_c = 1;
  a.robot_p = -1;
  a.t_c = 10;
  a.t_p = -1;
  a.after_c = synth::WriteBack(rs.rule(link).rhs[0], 1, rs.connectors());
  History h;
  h.modules = 4;
  h.applications = {a};
  EXPECT_EQ(CheckHistory(h, rs, 1.0).problems.size(), 1u);
  h.deaths = {{12.0, 3}};  // a robot died after it: the peer that never answered
  EXPECT_TRUE(CheckHistory(h, rs, 1.0).problems.empty());
  h.deaths = {{2.0, 3}};   // one that died long before cannot have been the peer
  EXPECT_EQ(CheckHistory(h, rs, 1.0).problems.size(), 1u);
}

}  // namespace
}  // namespace flotilla::world
