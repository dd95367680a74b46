#include "agent/sim_clock.h"

#include <gtest/gtest.h>

namespace flotilla::agent {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(SimClockTest, ExtrapolatesSamplesAndNeverRunsBackward) {
  SimClock c;
  EXPECT_FALSE(c.valid());
  EXPECT_EQ(c.Now(5 * kMs), 0);
  c.Update(/*sim*/ 1000 * kMs, /*rate*/ 100, /*wall*/ 10 * kMs);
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
  c.SetExact({/*anchor wall*/ 50 * kMs, /*anchor sim*/ 0, /*rate*/ 10});
  EXPECT_TRUE(c.exact());
  EXPECT_EQ(c.Now(60 * kMs), 100 * kMs);
  c.Update(0, 10, 60 * kMs);  // a sample from before: ignored
  EXPECT_EQ(c.Now(61 * kMs), 110 * kMs);
}

TEST(SimClockTest, APauseFreezesTimeAndAResumeGoesOnFromThere) {
  const ClockSegment run{0, 0, 10};
  const ClockSegment paused = run.Then(100 * kMs, 0);  // paused at 1 s simulated
  EXPECT_EQ(paused.anchor_sim_ns, 1000 * kMs);
  SimClock c;
  c.SetExact(run);
  EXPECT_EQ(c.Now(50 * kMs), 500 * kMs);
  c.SetExact(paused);
  EXPECT_TRUE(c.paused());
  EXPECT_EQ(c.Now(5000 * kMs), 1000 * kMs);
  // Nothing is due while time stands still; what is due now still is.
  EXPECT_EQ(c.WallUntil(1001 * kMs, 5000 * kMs), SimClock::kForever);
  EXPECT_EQ(c.WallUntil(1000 * kMs, 5000 * kMs), 0);
  // Resumed at twice the factor, from where it stood.
  c.SetExact(paused.Then(6000 * kMs, 20));
  EXPECT_FALSE(c.paused());
  EXPECT_EQ(c.Now(6010 * kMs), 1200 * kMs);
  EXPECT_EQ(c.segment(), 2u);
}

TEST(SimClockTest, ASampleLateForAPauseDoesNotTurnTimeBack) {
  // A robot on another host ran on at the old rate until the pause reached it.
  SimClock c;
  c.Update(0, 100, 0);
  EXPECT_EQ(c.Now(10 * kMs), 1000 * kMs);
  c.Update(/*paused at*/ 900 * kMs, 0, 10 * kMs);
  EXPECT_EQ(c.Now(20 * kMs), 1000 * kMs);  // holds where it was, never back
}

}  // namespace
}  // namespace flotilla::agent
