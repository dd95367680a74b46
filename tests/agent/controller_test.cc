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

// Robot 2 (the participant) gets a contact on slot 1 with robot 1, hears no
// offer, and asks the world to release the latch.
void LetTheContactTimeOut(Controller& hi) {
  Effects eh;
  hi.OnContact(1, 1, 3, eh);
  ASSERT_EQ(eh.timers.size(), 1u);
  Effects after;
  hi.OnTimer(eh.timers[0].id, after);
  ASSERT_EQ(after.latches.size(), 1u);
  EXPECT_FALSE(after.latches[0].keep);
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
  LetTheContactTimeOut(hi);
}

// An update offer that nobody answers (a peer starved of CPU, or a long burst
// of loss) gives up, but the update is still due: it is offered again later,
// so that a label is never left stale for good while the bond holds.
TEST(ControllerTest, AnUnansweredUpdateIsOfferedAgain) {
  const synth::Ruleset rs = Dimer();
  ControllerOptions o;
  o.max_tries = 3;
  Controller lo(1, rs, o, 7);
  Effects e;
  lo.OnContact(1, 9, 2, e);  // lo coordinates the link with robot 9
  const Message offer = e.sends.at(0).msg;
  Effects c;
  lo.OnMessage(1, {MsgType::kAccept, TxnKind::kLink, offer.txn, {0, 0}, 0, false, RejectReason::kBusy}, c);
  ASSERT_EQ(c.applied.size(), 1u);
  Effects u;
  lo.OnMessage(1, {MsgType::kDone, TxnKind::kLink, offer.txn, {}, 0, false, RejectReason::kBusy}, u);
  // Its label changed: it checks the bond for an update; robot 9 is silent.
  ASSERT_EQ(u.sends.size(), 1u);
  ASSERT_EQ(u.sends[0].msg.type, MsgType::kOffer);
  ASSERT_EQ(u.sends[0].msg.kind, TxnKind::kUpdate);
  const uint64_t first = u.sends[0].msg.txn;
  Effects step = u;
  for (int i = 0; i < 10 && lo.busy(); ++i) {
    ASSERT_FALSE(step.timers.empty());
    const uint64_t t = step.timers.back().id;
    step.Clear();
    lo.OnTimer(t, step);
  }
  ASSERT_FALSE(lo.busy());  // gave up on that offer...
  EXPECT_TRUE(step.latches.empty());  // ...without touching the bond
  EXPECT_TRUE(lo.bonded(1));
  ASSERT_EQ(step.timers.size(), 1u);  // ...and will check again
  Effects again;
  lo.OnTimer(step.timers[0].id, again);
  ASSERT_EQ(again.sends.size(), 1u);
  EXPECT_EQ(again.sends[0].msg.type, MsgType::kOffer);
  EXPECT_EQ(again.sends[0].msg.kind, TxnKind::kUpdate);
  EXPECT_NE(again.sends[0].msg.txn, first);
}

// A participant whose contact timer gave up on the offer (its peer starved of
// CPU) has asked the world to release the latch: an offer that arrives after
// that is not taken, so no link is applied over a latch that is going away.
TEST(ControllerTest, AnOfferAfterTheContactWasGivenUpIsNotTaken) {
  const synth::Ruleset rs = Dimer();
  Controller lo(1, rs, {}, 7), hi(2, rs, {}, 7);
  LetTheContactTimeOut(hi);
  Effects ea;
  lo.OnContact(3, 2, 1, ea);  // the coordinator, late
  Effects late;
  hi.OnMessage(1, ea.sends.at(0).msg, late);
  EXPECT_TRUE(late.applied.empty());
  for (const auto& s : late.sends) EXPECT_NE(s.msg.type, MsgType::kAccept);
  EXPECT_FALSE(hi.busy());
  EXPECT_EQ(hi.label(), (synth::Label{0, 0}));
}

// A bond lost without a rule (the peer died, or the world could not keep the
// link) leaves a label describing a structure that is gone: the robot takes
// the initial label again and says so. An unlink's own release is no loss.
TEST(ControllerTest, ARobotThatLosesABondWithoutARuleStartsAgain) {
  const synth::Ruleset rs = Dimer();
  Controller lo(1, rs, {}, 7), hi(2, rs, {}, 7);
  Effects ea, eb;
  lo.OnContact(3, 2, 1, ea);
  hi.OnContact(1, 1, 3, eb);
  Pump(lo, hi, 3, 1, ea, eb);
  ASSERT_TRUE(hi.bonded(1));
  const synth::Label held = hi.label();
  ASSERT_NE(held, (synth::Label{}));
  Effects lost;
  hi.OnReleased(1, lost);  // lo is gone
  EXPECT_FALSE(hi.bonded(1));
  EXPECT_EQ(hi.label(), (synth::Label{}));
  ASSERT_EQ(lost.resets.size(), 1u);
  EXPECT_EQ(lost.resets[0].before, held);
  EXPECT_EQ(hi.counters().resets, 1u);
  Effects again;
  hi.OnReleased(1, again);  // a second word of the same release changes nothing
  EXPECT_TRUE(again.resets.empty());
}

TEST(ControllerTest, AnUnlinkIsNoLoss) {
  const synth::Ruleset rs = Dimer();
  ControllerOptions o;
  o.unlink_rate_hz = 1;
  o.p_rev = 1;
  Controller lo(1, rs, o, 7), hi(2, rs, o, 7);
  Effects ea, eb;
  lo.OnContact(3, 2, 1, ea);
  hi.OnContact(1, 1, 3, eb);
  std::vector<Effects::Latch> latches;
  Pump(lo, hi, 3, 1, ea, eb, &latches);
  ASSERT_TRUE(lo.bonded(3));
  // lo keeps the bond's unlink clock: fire its timers until it offers.
  Effects t;
  for (uint64_t id = 1; id < 50 && lo.bonded(3) && !lo.busy(); ++id) {
    t.Clear();
    lo.OnTimer(id, t);
  }
  ASSERT_TRUE(lo.busy());
  Effects back;
  Pump(lo, hi, 3, 1, t, back);
  EXPECT_FALSE(lo.bonded(3));
  EXPECT_FALSE(hi.bonded(1));
  Effects rl, rh;
  lo.OnReleased(3, rl);
  hi.OnReleased(1, rh);
  EXPECT_TRUE(rl.resets.empty());
  EXPECT_TRUE(rh.resets.empty());
  EXPECT_EQ(lo.label(), (synth::Label{}));  // the unlink rule wrote it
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
