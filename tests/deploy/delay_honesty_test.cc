// The real-time factor against the delays a run studies (deploy/report/delay_honesty.h).
#include "deploy/report/delay_honesty.h"

#include <gtest/gtest.h>

namespace flotilla::deploy {
namespace {

agent::DelaySpec Delay(const std::string& text) {
  auto d = agent::ParseDelay(text);
  EXPECT_TRUE(d.ok()) << text;
  return *d;
}

TEST(DelayHonestyTest, TheSmallestDelayOfEachForm) {
  EXPECT_DOUBLE_EQ(SmallestDelay(Delay("0")), 0);
  EXPECT_DOUBLE_EQ(SmallestDelay(Delay("const:0.2")), 0.2);
  EXPECT_DOUBLE_EQ(SmallestDelay(Delay("uniform:0.05,0.5")), 0.05);
  EXPECT_DOUBLE_EQ(SmallestDelay(Delay("uniform:0,0.5")), 0.5);
  EXPECT_DOUBLE_EQ(SmallestDelay(Delay("normal:0.1,0.02")), 0.06);
  EXPECT_DOUBLE_EQ(SmallestDelay(Delay("normal:0.1,0.2")), 0.1);
  EXPECT_DOUBLE_EQ(SmallestDelay(Delay("exp:0.3")), 0.3);
}

TEST(DelayHonestyTest, AFactorIsWarnedOfOnlyWhenTheErrorPassesATenthOfTheSmallestDelay) {
  // 1 s delays: at 50x, 2 ms of bus is 0.1 s, a tenth: not warned; at 51x it is.
  EXPECT_FALSE(DelayWarning(50, 1.0, 50 * kTypicalBusHopP99WallS, false));
  const auto w = DelayWarning(400, 0.1, 400 * kTypicalBusHopP99WallS, false);
  ASSERT_TRUE(w);
  EXPECT_NE(w->find("choose --rtf 5 or less"), std::string::npos) << *w;
  EXPECT_FALSE(DelayWarning(400, 0, 1.0, true));  // nothing emulated: nothing to be off
  EXPECT_DOUBLE_EQ(HonestFactor(0.1, 2e-3), 5);
}

}  // namespace
}  // namespace flotilla::deploy
