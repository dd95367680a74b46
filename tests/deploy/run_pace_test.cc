// A run's pace and its end as the progress lines say them.
#include "deploy/launch/run_pace.h"

#include <gtest/gtest.h>

namespace flotilla::deploy::launch {
namespace {

TEST(RunPaceTest, NothingUntilASecondOfStatuses) {
  RunPace p(PaceLimits{});
  EXPECT_EQ(p.Text(), "");
  p.Note(0, 0, 0, 0, 4);
  p.Note(0.5, 50, 10, 0, 4);
  EXPECT_EQ(p.Text(), "");
  p.Note(1, 100, 20, 0, 4);
  EXPECT_EQ(p.Text(), "  100 s/s  20 encounters/s");  // no yield yet: no end to tell
}

TEST(RunPaceTest, TheEarliestEndTheLimitsGiveWithItsCause) {
  RunPace p(PaceLimits{/*time_limit_s=*/2000, /*wall_limit_s=*/60});
  p.Note(0, 0, 0, 0, 4);
  p.Note(2, 200, 40, 0, 4);
  EXPECT_EQ(p.Text(), "  100 s/s  20 encounters/s  ends in about 18 s (time limit)");
  RunPace w(PaceLimits{/*time_limit_s=*/0, /*wall_limit_s=*/30});
  w.Note(0, 0, 0, 0, 0);
  w.Note(10, 100, 5, 0, 0);
  EXPECT_EQ(w.Text(), "  10 s/s  0.5 encounters/s  ends in about 20 s (wall limit)");
}

TEST(RunPaceTest, ATargetYieldGivesAnEstimateAtItsPaceSoFar) {
  RunPace p(PaceLimits{});
  p.Note(0, 0, 0, 0, 4);
  p.Note(10, 1000, 100, 1, 4);  // a quarter of the target in 1,000 s: 3,000 s more at 100 s/s
  EXPECT_EQ(p.Text(), "  100 s/s  10 encounters/s  ends in about 30 s (target yield, at its pace so far)");
  p.Note(11, 1100, 110, 4, 4);  // reached: nothing to estimate
  EXPECT_EQ(p.Text(), "  100 s/s  10 encounters/s");
}

TEST(RunPaceTest, ThePaceIsTheLastSecondsAndAPauseStartsItAgain) {
  RunPace p(PaceLimits{});
  for (int s = 0; s <= 30; ++s) p.Note(s, s < 20 ? s * 10.0 : 200 + (s - 20) * 100.0, 0, 0, 0);
  EXPECT_EQ(p.Text(), "  100 s/s  0 encounters/s");  // not the whole run's average
  p.Forget();
  EXPECT_EQ(p.Text(), "");
  p.Note(40, 0, 0, 0, 0);  // a new run's clock starts over
  p.Note(42, 10, 0, 0, 0);
  EXPECT_EQ(p.Text(), "  5 s/s  0 encounters/s");
}

TEST(RunPaceTest, FastRatesAreWholeNumbersNotExponents) {
  RunPace p(PaceLimits{});
  p.Note(0, 0, 0, 0, 0);
  p.Note(2, 6024, 6100, 0, 0);
  EXPECT_EQ(p.Text(), "  3012 s/s  3050 encounters/s");
  p.Note(4, 6026, 6100, 0, 0);
  EXPECT_EQ(p.Text(), "  1506 s/s  1525 encounters/s");
}

TEST(RunPaceTest, DurationsReadAsAPersonReadsThem) {
  EXPECT_EQ(HumanDuration(35.4), "35 s");
  EXPECT_EQ(HumanDuration(-2), "0 s");
  EXPECT_EQ(HumanDuration(240), "4 min");
  EXPECT_EQ(HumanDuration(9000), "2.5 h");
}

}  // namespace
}  // namespace flotilla::deploy::launch
