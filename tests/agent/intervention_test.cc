// Interventions as a pure model: robot sets, the link each hop takes over
// time, and a robot's kill.
#include "agent/intervention.h"

#include <gtest/gtest.h>

namespace flotilla::agent {
namespace {

TEST(RobotSetTest, RangesAndListsAreMergedAndChecked) {
  auto s = RobotSet::Parse("14, 0-3,4-6 ,2", 24);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->ToString(), "0-6,14");
  EXPECT_TRUE(s->Has(0));
  EXPECT_TRUE(s->Has(6));
  EXPECT_FALSE(s->Has(7));
  EXPECT_TRUE(s->Has(14));
  EXPECT_FALSE(s->Has(15));
  auto all = RobotSet::Parse("", 24);
  ASSERT_TRUE(all.ok());
  EXPECT_TRUE(all->all());
  EXPECT_TRUE(all->Has(23));
  for (const char* bad : {"24", "3-1", "a", "1,,2", "-1", "1-", "0x3"}) {
    auto b = RobotSet::Parse(bad, 24);
    EXPECT_FALSE(b.ok()) << bad;
  }
  auto out = RobotSet::Parse("20-30", 24);
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.status().message().find("robot 30 is not in the swarm"), std::string::npos) << out.status();
}

Intervention Link(double at, const std::string& robots, double delay) {
  Intervention x;
  x.at_s = at;
  x.kind = Intervention::Kind::kLink;
  x.robots = *RobotSet::Parse(robots, 24);
  x.link.delay = DelaySpec{DelaySpec::Kind::kConstant, delay, 0, {}};
  return x;
}

// The latest change that names either robot of a hop, from its time on.
TEST(LinkScheduleTest, AHopTakesTheLatestChangeThatNamesEitherRobot) {
  LinkOptions base;
  base.delay.a = 0.5;
  Intervention restore;
  restore.at_s = 300;
  restore.kind = Intervention::Kind::kRestoreLink;
  restore.robots = *RobotSet::Parse("0-5", 24);
  const LinkSchedule s(base, {restore, Link(200, "4-11", 2), Link(100, "0-11", 1)});  // any order
  EXPECT_DOUBLE_EQ(s.At(99.9, 0, 20).delay.a, 0.5);
  EXPECT_DOUBLE_EQ(s.At(100, 0, 20).delay.a, 1);
  EXPECT_DOUBLE_EQ(s.At(100, 20, 0).delay.a, 1) << "the receiver named: the hop changes too";
  EXPECT_DOUBLE_EQ(s.At(150, 12, 20).delay.a, 0.5) << "neither named";
  EXPECT_DOUBLE_EQ(s.At(250, 0, 3).delay.a, 1);
  EXPECT_DOUBLE_EQ(s.At(250, 0, 5).delay.a, 2) << "5 is named by the later change";
  EXPECT_DOUBLE_EQ(s.At(250, 0, 4).delay.a, 2);
  EXPECT_DOUBLE_EQ(s.At(300, 0, 20).delay.a, 0.5) << "restored";
  EXPECT_DOUBLE_EQ(s.At(300, 8, 1).delay.a, 0.5) << "the latest naming either is the restore";
  EXPECT_DOUBLE_EQ(s.At(300, 8, 20).delay.a, 2);
}

TEST(LinkScheduleTest, AKillIsNoLinkChangeAndHasItsTime) {
  Intervention kill;
  kill.at_s = 50;
  kill.kind = Intervention::Kind::kKill;
  kill.robots = *RobotSet::Parse("3,7", 24);
  Intervention later = kill;
  later.at_s = 80;
  later.robots = *RobotSet::Parse("3", 24);
  const std::vector<Intervention> schedule = {later, kill};
  LinkOptions base;
  base.delay.a = 0.25;
  EXPECT_DOUBLE_EQ(LinkSchedule(base, schedule).At(100, 3, 7).delay.a, 0.25);
  EXPECT_EQ(KillTime(schedule, 3), 50);
  EXPECT_EQ(KillTime(schedule, 3, 50), 80) << "after the first: the next";
  EXPECT_EQ(KillTime(schedule, 7, 50), std::nullopt);
  EXPECT_EQ(KillTime(schedule, 4), std::nullopt);
  EXPECT_EQ(kill.Describe(), "kill robots 3,7");
  EXPECT_EQ(Link(1, "0-11", 2).Describe(), "link of robots 0-11: delay const:2");
}

}  // namespace
}  // namespace flotilla::agent
