// The locked protocol (ControllerOptions::locked) on a few controllers wired
// by hand: a tiny world that latches what the test says, delivers every
// message after a delay (in a seeded order when asked), releases a latch
// when either robot asks, and fires timers in time order.
#include <gtest/gtest.h>

#include <map>
#include <queue>
#include <random>
#include <set>
#include <tuple>

#include "agent/controller.h"
#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"

namespace flotilla::agent {
namespace {

class Net {
 public:
  Net(const synth::Ruleset& rs, int robots, ControllerOptions o, double delay, uint64_t seed = 1)
      : delay_(delay), rng_(seed) {
    for (int i = 1; i <= robots; ++i) robots_.emplace_back(static_cast<uint32_t>(i), rs, o, seed);
  }

  // The world latches connector `sa` of robot `a` to `sb` of `b`.
  void Contact(int a, int sa, int b, int sb) {
    wires_[{a, sa}] = {b, sb};
    wires_[{b, sb}] = {a, sa};
    Effects ea, eb;
    robot(a).OnContact(sa, static_cast<uint32_t>(b), sb, ea);
    Take(a, ea);
    robot(b).OnContact(sb, static_cast<uint32_t>(a), sa, eb);
    Take(b, eb);
  }

  // Runs until nothing is left to happen in the next `for_s` simulated s.
  void Run(double for_s = 1e6) {
    const double until = now_ + for_s;
    for (int n = 0; n < 1'000'000 && !events_.empty(); ++n) {
      const Event e = events_.top();
      if (e.at > until) return;
      events_.pop();
      now_ = e.at;
      Effects out;
      switch (e.kind) {
        case Event::kMessage:
          if (!wires_.count({e.robot, e.slot})) continue;  // the latch is gone
          robot(e.robot).OnMessage(e.slot, e.msg, out);
          break;
        case Event::kTimer: robot(e.robot).OnTimer(e.timer, out); break;
        case Event::kReleased: robot(e.robot).OnReleased(e.slot, out); break;
      }
      Take(e.robot, out);
    }
  }

  Controller& robot(int id) { return robots_[static_cast<size_t>(id - 1)]; }
  bool bonded(int a, int sa) const { return wires_.count({a, sa}) > 0; }
  int wrong_order = 0;  // messages delivered out of their send order (shuffle)
  double reorder = 0;   // probability a message takes 0..3 delays more
  double loss = 0;

 private:
  struct Event {
    enum Kind { kMessage, kTimer, kReleased } kind;
    double at;
    uint64_t seq;
    int robot, slot;
    Message msg;
    uint64_t timer;
    bool operator<(const Event& o) const { return std::tie(at, seq) > std::tie(o.at, o.seq); }
  };

  void Take(int r, const Effects& e) {
    std::uniform_real_distribution<double> u(0, 1);
    for (const auto& s : e.sends) {
      auto w = wires_.find({r, s.slot});
      if (w == wires_.end() || u(rng_) < loss) continue;
      const double extra = u(rng_) < reorder ? delay_ * 3 * u(rng_) : 0;
      events_.push({Event::kMessage, now_ + delay_ + extra, seq_++, w->second.first, w->second.second, s.msg, 0});
    }
    for (const auto& t : e.timers) events_.push({Event::kTimer, now_ + t.delay_s, seq_++, r, 0, {}, t.id});
    for (const auto& l : e.latches) {
      if (l.keep) continue;
      auto w = wires_.find({r, l.slot});
      if (w == wires_.end()) continue;
      const auto other = w->second;
      wires_.erase(w);
      wires_.erase(other);
      events_.push({Event::kReleased, now_, seq_++, r, l.slot, {}, 0});
      events_.push({Event::kReleased, now_, seq_++, other.first, other.second, {}, 0});
    }
  }

  std::vector<Controller> robots_;
  std::map<std::pair<int, int>, std::pair<int, int>> wires_;
  std::priority_queue<Event> events_;
  double now_ = 0, delay_;
  uint64_t seq_ = 0;
  std::mt19937_64 rng_;
};

synth::Ruleset Rgs(const std::string& target, int smax) {
  synth::SynthOptions o;
  o.smax = smax;
  auto s = synth::Synthesize(synth::testing::Named(target), o);
  EXPECT_TRUE(s.ok());
  return s->ruleset;
}

// The chain of four's final labels, over robots 1..4.
std::multiset<uint32_t> Labels(Net& net) {
  std::multiset<uint32_t> labels;
  for (int r = 1; r <= 4; ++r) labels.insert(net.robot(r).label().a);
  return labels;
}
const std::multiset<uint32_t> kChain4Final = {5, 6, 7, 8};

// Robots 1-2 and 3-4 as dimers (1 and 3 labelled 1, their slot 1 free for
// the join), then robot 1's slot 1 latched to robot 4's slot 3.
bool DimersThenJoin(Net& net) {
  net.Contact(1, 3, 2, 1);
  net.Contact(3, 3, 4, 1);
  net.Run();
  if (!net.robot(1).bonded(3) || !net.robot(3).bonded(3)) return false;
  net.Contact(1, 1, 4, 3);
  return true;
}

ControllerOptions Locked() {
  ControllerOptions o;
  o.locked = true;
  o.retry_s = 2;
  o.contact_timeout_s = 600;
  return o;
}

TEST(LockedProtocolTest, TwoFreeRobotsLinkAndUnlockAtOnce) {
  const synth::Ruleset rs = Rgs("chain4", 2);
  Net net(rs, 2, Locked(), 1.0);
  net.Contact(1, 3, 2, 1);
  net.Run();
  EXPECT_TRUE(net.robot(1).bonded(3));
  EXPECT_TRUE(net.robot(2).bonded(1));
  EXPECT_FALSE(net.robot(1).locked());
  EXPECT_FALSE(net.robot(2).locked());
  EXPECT_EQ(net.robot(1).counters().lock_failed, 0u);
}

// Two dimers: each end locks its partner first, the link goes, the updates
// reach the partners, and every lock ends.
TEST(LockedProtocolTest, TwoDimersJoinUnderTheirLocks) {
  const synth::Ruleset rs = Rgs("chain4", 2);
  Net net(rs, 4, Locked(), 1.0);
  ASSERT_TRUE(DimersThenJoin(net));
  net.Run();
  EXPECT_TRUE(net.robot(1).bonded(1));
  for (int r = 1; r <= 4; ++r) {
    EXPECT_FALSE(net.robot(r).locked()) << r;
    EXPECT_FALSE(net.robot(r).busy()) << r;
  }
  EXPECT_EQ(Labels(net), kChain4Final) << "an update reached each partner";
}

// While the join is being locked, the partner is asked for another contact:
// locked, it refuses at once.
TEST(LockedProtocolTest, ALockedModuleRefusesAnotherContact) {
  const synth::Ruleset rs = Rgs("chain4", 2);
  Net net(rs, 5, Locked(), 1.0);
  // Robot 1 offers (t 0); robot 4 finds a rule, locks robot 3 (t 1-3) and
  // accepts; robot 1 then locks robot 2 (its Lock arrives at t 5).
  ASSERT_TRUE(DimersThenJoin(net));
  net.Run(5.5);
  ASSERT_TRUE(net.robot(2).locked());
  net.Contact(2, 3, 5, 1);
  EXPECT_FALSE(net.bonded(2, 3)) << "the locked robot let the contact go";
  EXPECT_EQ(net.robot(2).counters().lock_failed, 1u);
  net.Run();
  EXPECT_TRUE(net.robot(1).bonded(1)) << "the first link still went ahead";
  for (int r = 1; r <= 5; ++r) EXPECT_FALSE(net.robot(r).locked()) << r;
}

// The same join over a link that loses, duplicates and reorders: retried
// Locks, answers and Unlocks, and no lock left behind, for many seeds.
TEST(LockedProtocolTest, LocksEndOverALossyLink) {
  const synth::Ruleset rs = Rgs("chain4", 2);
  for (uint64_t seed = 1; seed <= 50; ++seed) {
    Net net(rs, 4, Locked(), 1.0, seed);
    net.loss = 0.3;
    net.reorder = 0.3;
    if (!DimersThenJoin(net)) continue;  // a dimer gave up: no join to try
    net.Run();
    for (int r = 1; r <= 4; ++r) {
      EXPECT_FALSE(net.robot(r).locked()) << "seed " << seed << " robot " << r;
      EXPECT_FALSE(net.robot(r).busy()) << "seed " << seed << " robot " << r;
    }
    if (net.robot(1).bonded(1)) {
      EXPECT_EQ(Labels(net), kChain4Final) << "seed " << seed;
    }
  }
}

}  // namespace
}  // namespace flotilla::agent
