#include "agent/sample_limits.h"

#include <gtest/gtest.h>

#include "synth/rule_text.h"

namespace flotilla::agent {
namespace {

TEST(SampleLimitsTest, KnowsTheSwarmsRobotsConnectorsLabelsAndRules) {
  const synth::Ruleset rs(4, {*synth::ParsePaperRule("(0,0) (0,0) -> (1,1)-(2,1)", 4),
                              *synth::ParsePaperRule("(1,1)-(2,1) -> (3,2)-(4,1)", 4)});
  const SampleLimits l(rs, 6);
  EXPECT_TRUE(l.Robot(5));
  EXPECT_FALSE(l.Robot(6));
  EXPECT_FALSE(l.Robot(0xFFFFFFFFu));
  EXPECT_FALSE(l.Connector(0));
  EXPECT_TRUE(l.Connector(4));
  EXPECT_FALSE(l.Connector(5));
  EXPECT_TRUE(l.ConnectorOrNone(0));
  for (uint32_t a : {0u, 1u, 2u, 3u, 4u}) EXPECT_TRUE(l.LabelA(a)) << a;
  EXPECT_FALSE(l.LabelA(5));
  EXPECT_FALSE(l.LabelA(1u << 31));
  EXPECT_TRUE(l.Rule(1));
  EXPECT_FALSE(l.Rule(2));
}

TEST(SeqWindowTest, RefusesRepeatsAndTheTooOldAndTakesReordering) {
  SeqWindow w;
  EXPECT_FALSE(w.Accept(0));
  EXPECT_TRUE(w.Accept(1));
  EXPECT_FALSE(w.Accept(1));
  EXPECT_TRUE(w.Accept(5));
  EXPECT_TRUE(w.Accept(3));  // late, within the window
  EXPECT_FALSE(w.Accept(3));
  EXPECT_TRUE(w.Accept(2));
  EXPECT_TRUE(w.Accept(4));
  EXPECT_FALSE(w.Accept(5));
  EXPECT_TRUE(w.Accept(5 + SeqWindow::kWidth - 1));
  EXPECT_FALSE(w.Accept(5));                             // seen, still inside
  EXPECT_FALSE(w.Accept(SeqWindow::kWidth - 1 + 5 - SeqWindow::kWidth));  // 4: fell out
  EXPECT_TRUE(w.Accept(6));                              // never seen, still inside
  EXPECT_TRUE(w.Accept(100000));
  EXPECT_FALSE(w.Accept(100000 - SeqWindow::kWidth));
  EXPECT_TRUE(w.Accept(100000 - SeqWindow::kWidth + 1));
  EXPECT_FALSE(w.Accept(100000 - SeqWindow::kWidth + 1));
}

TEST(SeqWindowTest, EveryNumberOnceInAnyOrderWithinTheWidth) {
  SeqWindow w;
  // Blocks of 200 in reverse order: each number is accepted exactly once.
  for (uint64_t base = 1; base < 5000; base += 200) {
    for (uint64_t s = base + 199; s >= base; --s) EXPECT_TRUE(w.Accept(s)) << s;
    for (uint64_t s = base; s < base + 200; ++s) EXPECT_FALSE(w.Accept(s)) << s;
  }
}

}  // namespace
}  // namespace flotilla::agent
