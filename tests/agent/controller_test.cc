// The controller core alone: two robots wired back to back by hand.
#include "agent/controller.h"

#include <gtest/gtest.h>

#include "synth/rule_text.h"

namespace flotilla::agent {
namespace {

synth::Ruleset Dimer() {
  return synth::Ruleset(4, {*synth::ParsePaperRule("(0,0) (0,0) -> (1,1)-(2,1)", 4),
                            *synth::ParsePaperRule("(1,1)-(2,1) -> (0,0) (0,0)", 4)});
}

// Delivers every message at once, in order, until nothing moves.
void Pump(Controller& a, Controller& b, int slot_a, int slot_b, Effects& ea, Effects& eb,
          std::vector<Effects::Latch>* latches_a = nullptr) {
  for (int round = 0; round < 100 && (!ea.sends.empty() || !eb.sends.empty()); ++round) {
    Effects na, nb;
    for (const auto& s : ea.sends) b.OnMessage(slot_b, s.msg, nb);
    for (const auto& s : eb.sends) a.OnMessage(slot_a, s.msg, na);
    if (latches_a) latches_a->insert(latches_a->end(), na.latches.begin(), na.latches.end());
    ea = na;
    eb = nb;
  }
}

TEST(ControllerTest, TwoIsolatedRobotsLinkAsADimer) {
  const synth::Ruleset rs = Dimer();
  Controller lo(1, rs, {}, 7), hi(2, rs, {}, 7);
  Effects ea, eb;
  lo.OnContact(3, 2, 1, ea);
  hi.OnContact(1, 1, 3, eb);
  ASSERT_EQ(ea.sends.size(), 1u);  // the lower id offers
  EXPECT_EQ(ea.sends[0].msg.type, MsgType::kOffer);
  EXPECT_TRUE(eb.sends.empty());
  EXPECT_TRUE(lo.busy());
  Pump(lo, hi, 3, 1, ea, eb);
  EXPECT_FALSE(lo.busy());
  EXPECT_FALSE(hi.busy());
  EXPECT_TRUE(lo.bonded(3));
  EXPECT_TRUE(hi.bonded(1));
  // One got label 1, the other 2, each with l_n on the bonded connector.
  EXPECT_EQ(lo.label().a + hi.label().a, 3u);
  EXPECT_EQ(lo.label().n, 3);
  EXPECT_EQ(hi.label().n, 1);
}

TEST(ControllerTest, ABusyParticipantRejectsAndTheLatchIsReleased) {
  const synth::Ruleset rs = Dimer();
  Controller lo(1, rs, {}, 7), hi(2, rs, {}, 7), other(0, rs, {}, 7);
  Effects e0, e2, ignored;
  // hi is busy coordinating... it is the higher id, so make it busy as participant.
  other.OnContact(1, 2, 2, e0);  // other (id 0) offers to hi on hi's slot 2
  hi.OnContact(2, 0, 1, ignored);
  hi.OnMessage(2, e0.sends.at(0).msg, e2);  // hi accepts: now busy
  ASSERT_TRUE(hi.busy());
  Effects ea, eb;
  lo.OnContact(3, 2, 1, ea);
  hi.OnContact(1, 1, 3, eb);
  hi.OnMessage(1, ea.sends.at(0).msg, eb);  // lo's offer meets a busy robot
  ASSERT_EQ(eb.sends.size(), 1u);
  EXPECT_EQ(eb.sends[0].msg.type, MsgType::kReject);
  Effects back;
  lo.OnMessage(3, eb.sends[0].msg, back);
  ASSERT_EQ(back.latches.size(), 1u);
  EXPECT_FALSE(back.latches[0].keep);
  EXPECT_FALSE(lo.busy());
  EXPECT_EQ(lo.label(), (synth::Label{0, 0}));
}

TEST(ControllerTest, EveryWaitTimesOut) {
  const synth::Ruleset rs = Dimer();
  ControllerOptions o;
  o.max_tries = 3;
  Controller lo(1, rs, o, 7);
  Effects e;
  lo.OnContact(3, 2, 1, e);  // the peer never answers
  int sends = 0;
  for (int i = 0; i < 10 && lo.busy(); ++i) {
    ASSERT_FALSE(e.timers.empty());
    const uint64_t t = e.timers.back().id;
    sends += static_cast<int>(e.sends.size());
    e.Clear();
    lo.OnTimer(t, e);
  }
  EXPECT_FALSE(lo.busy());
  EXPECT_EQ(sends, 3);
  ASSERT_EQ(e.latches.size(), 1u);
  EXPECT_FALSE(e.latches[0].keep);  // gave up: release
  Controller hi(2, rs, o, 7);  // a participant waits for the offer only so long
  Effects eh;
  hi.OnContact(1, 1, 3, eh);
  ASSERT_EQ(eh.timers.size(), 1u);
  Effects after;
  hi.OnTimer(eh.timers[0].id, after);
  ASSERT_EQ(after.latches.size(), 1u);
  EXPECT_FALSE(after.latches[0].keep);
}

TEST(ControllerTest, DuplicatesAreNotAppliedTwice) {
  const synth::Ruleset rs = Dimer();
  Controller lo(1, rs, {}, 7), hi(2, rs, {}, 7);
  Effects ea, eb;
  lo.OnContact(3, 2, 1, ea);
  hi.OnContact(1, 1, 3, eb);
  const Message offer = ea.sends.at(0).msg;
  Effects r1, r2;
  hi.OnMessage(1, offer, r1);
  hi.OnMessage(1, offer, r2);  // a duplicate offer: the same accept again
  ASSERT_EQ(r2.sends.size(), 1u);
  EXPECT_EQ(r2.sends[0].msg.type, MsgType::kAccept);
  Effects c1, c2;
  lo.OnMessage(3, r1.sends.at(0).msg, c1);
  lo.OnMessage(3, r2.sends.at(0).msg, c2);  // duplicate accept: commit again, apply once
  EXPECT_EQ(c1.applied.size(), 1u);
  EXPECT_TRUE(c2.applied.empty());
  Effects d1, d2;
  hi.OnMessage(1, c1.sends.at(0).msg, d1);
  hi.OnMessage(1, c1.sends.at(0).msg, d2);  // duplicate commit: done again, apply once
  EXPECT_EQ(d1.applied.size(), 1u);
  EXPECT_TRUE(d2.applied.empty());
  ASSERT_EQ(d2.sends.size(), 1u);
  EXPECT_EQ(d2.sends[0].msg.type, MsgType::kDone);
}

}  // namespace
}  // namespace flotilla::agent
