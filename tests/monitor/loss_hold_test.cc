// Leavings held for their grace: released in order once it is over, all at
// once when asked (the end was heard), and before a robot's news when the
// robot came back.
#include "monitor/loss_hold.h"

#include <gtest/gtest.h>

namespace flotilla::monitor {
namespace {

pb::RobotStatus Leaving(uint32_t robot) {
  pb::RobotStatus s;
  s.set_robot_id(robot);
  s.set_lost(true);
  return s;
}

pb::RobotStatus News(uint32_t robot, int64_t sim_ns) {
  pb::RobotStatus s;
  s.set_robot_id(robot);
  s.set_sim_time_ns(sim_ns);
  return s;
}

TEST(LossHoldTest, ALeavingWaitsItsGraceThenIsToldWithTheTimeItWasHeard) {
  LossHold hold(100);
  std::vector<pb::RobotStatus> batch = {News(1, 5), Leaving(2), News(3, 7)};
  hold.Take(batch, /*wall_ns=*/1000, /*sim_ns=*/42);
  ASSERT_EQ(batch.size(), 2u);
  EXPECT_EQ(batch[0].robot_id(), 1u);
  EXPECT_EQ(batch[1].robot_id(), 3u);
  EXPECT_EQ(hold.next_due_ns(), 1100);
  EXPECT_TRUE(hold.Release(1099, false).empty());
  std::vector<pb::RobotStatus> due = hold.Release(1100, false);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].robot_id(), 2u);
  EXPECT_TRUE(due[0].lost());
  EXPECT_EQ(due[0].sim_time_ns(), 42);
  EXPECT_TRUE(hold.empty());
  EXPECT_EQ(hold.next_due_ns(), std::numeric_limits<int64_t>::max());
}

TEST(LossHoldTest, TheEndReleasesEveryLeavingInTheOrderHeard) {
  LossHold hold(100);
  std::vector<pb::RobotStatus> first = {Leaving(4), Leaving(4)};
  hold.Take(first, 1000, 1);
  std::vector<pb::RobotStatus> second = {Leaving(0)};
  hold.Take(second, 1050, 2);
  EXPECT_TRUE(first.empty());
  EXPECT_TRUE(second.empty());
  std::vector<pb::RobotStatus> all = hold.Release(1000, true);
  ASSERT_EQ(all.size(), 2u);  // robot 4's second leaving is the same leaving
  EXPECT_EQ(all[0].robot_id(), 4u);
  EXPECT_EQ(all[1].robot_id(), 0u);
  EXPECT_TRUE(hold.empty());
}

TEST(LossHoldTest, ARobotHeardAgainHadLeftFirst) {
  LossHold hold(100);
  std::vector<pb::RobotStatus> gone = {Leaving(5)};
  hold.Take(gone, 1000, 3);
  std::vector<pb::RobotStatus> back = {News(6, 8), News(5, 9)};
  hold.Take(back, 1010, 9);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[0].robot_id(), 6u);
  EXPECT_EQ(back[1].robot_id(), 5u);
  EXPECT_TRUE(back[1].lost());
  EXPECT_EQ(back[1].sim_time_ns(), 3);
  EXPECT_EQ(back[2].robot_id(), 5u);
  EXPECT_FALSE(back[2].lost());
  EXPECT_TRUE(hold.empty());
}

}  // namespace
}  // namespace flotilla::monitor
