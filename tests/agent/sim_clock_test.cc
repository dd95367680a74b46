#include "agent/sim_clock.h"

#include <gtest/gtest.h>

namespace flotilla::agent {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(SimClockTest, ExtrapolatesSamplesAndNeverRunsBackward) {
  SimClock c;
  EXPECT_FALSE(c.valid());
  EXPECT_EQ(c.Now(5 * kMs), 0);
  c.Update(/*sim*/ 1000 * kMs, /*rtf*/ 100, /*wall*/ 10 * kMs);
  EXPECT_EQ(c.Now(10 * kMs), 1000 * kMs);
  EXPECT_EQ(c.Now(11 * kMs), 1100 * kMs);  // 1 ms wall is 100 ms simulated
  // A late sample that would put the clock back is absorbed.
  c.Update(1050 * kMs, 100, 11 * kMs);
  EXPECT_EQ(c.Now(11 * kMs), 1100 * kMs);
  EXPECT_EQ(c.Now(12 * kMs), 1150 * kMs);
  EXPECT_EQ(c.WallUntil(1250 * kMs, 12 * kMs), 1 * kMs + 1);
  EXPECT_EQ(c.WallUntil(1000 * kMs, 12 * kMs), 0);
}

TEST(SimClockTest, TheExactClockIgnoresSamples) {
  SimClock c;
  c.SetExact(/*epoch*/ 50 * kMs, /*rtf*/ 10);
  EXPECT_TRUE(c.exact());
  EXPECT_EQ(c.Now(60 * kMs), 100 * kMs);
  c.Update(0, 10, 60 * kMs);  // a sample from before: ignored
  EXPECT_EQ(c.Now(61 * kMs), 110 * kMs);
}

}  // namespace
}  // namespace flotilla::agent
