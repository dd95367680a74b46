// The agent level (controllers on virtual time) against the microscopic
// model, under loss, with a broken controller, and for determinism.
#include "world/agent_world.h"

#include <gtest/gtest.h>

#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"
#include "tests/test_sizes.h"
#include "world/ensemble.h"
#include "world/history.h"
#include "world/yield_stats.h"

namespace flotilla::world {
namespace {

synth::Ruleset Rgs(const synth::Target& t) {
  synth::SynthOptions o;
  auto s = synth::Synthesize(t, o);
  EXPECT_TRUE(s.ok());
  return s->ruleset;
}

// With 20 % loss, duplication and reordering, every run still reaches the
// maximum yield and its history is a valid sequence of grammar steps.
TEST(AgentWorldTest, LossyLinksStillAssembleAndTheHistoryChecks) {
  const synth::Target t = synth::testing::Named("chain6");
  const synth::Ruleset rs = Rgs(t);
  AgentOptions a;
  a.steps = 300000;
  a.sample_every = 10000;
  a.stop_at_yield = 4;
  a.record_history = true;
  // Each robot meets another every two minutes or so; updates take well
  // under a second. (Faster meetings make propagation-delay faults likely:
  // that is what the delay sweep measures.)
  a.encounter_rate_hz = 0.1;
  a.controller.retry_s = 0.25;
  a.link.delay = *agent::ParseDelay("uniform:0.05,0.2");
  a.link.loss = a.link.duplication = a.link.reordering = 0.2;
  // A link rule that fires on a stale label (an update still travelling) can
  // make a wrong structure: that is the propagation-delay fault, rare at this
  // rate. Every run without one must reach the maximum yield.
  int reached = 0, stale_runs = 0;
  const int runs = flotilla::testing::Sized(100, 25);
  for (int run = 0; run < runs; ++run) {
    const AgentRunResult r = RunAgents(rs, t, a, 5, static_cast<uint64_t>(run));
    const CheckReport rep = CheckHistory(r.history, rs, 10.0);
    EXPECT_TRUE(rep.ok()) << "run " << run << ": " << rep.problems.front();
    EXPECT_GT(rep.applications, 20u);
    EXPECT_LE(r.faults.wrong_structures, r.faults.stale_firings) << "run " << run;
    if (r.faults.stale_firings > 0) {
      ++stale_runs;
      continue;
    }
    reached += r.run.final_yield == 4;
  }
  EXPECT_LE(stale_runs, 5);
  EXPECT_EQ(reached + stale_runs, runs);
}

// The locked protocol (agent/PROTOCOL.md): a link or unlink waits until its
// sub-assemblies are locked and quiescent. At a 10 s hop delay with 20 %
// loss, duplication and reordering, plain RGS fires link rules on stale
// labels and builds wrong structures; locked, the same runs build none, and
// every history checks.
TEST(AgentWorldTest, TheLockedProtocolBuildsNoWrongStructureAtLongDelays) {
  const synth::Target t = synth::testing::Named("chain6");
  const synth::Ruleset rs = Rgs(t);
  AgentOptions a;
  a.steps = 40000;
  a.sample_every = 10000;
  a.stop_at_yield = 4;
  a.record_history = true;
  a.encounter_rate_hz = 0.4;
  a.latch_timeout_s = 600;
  a.controller.contact_timeout_s = 600;
  a.controller.retry_s = 5;
  a.link.delay = *agent::ParseDelay("const:10");
  a.link.loss = a.link.duplication = a.link.reordering = 0.2;
  uint64_t plain_wrong = 0, locked_wrong = 0, locked_stale = 0, locked_yield = 0;
  for (uint64_t run = 0; run < 20; ++run) {
    a.controller.locked = false;
    plain_wrong += RunAgents(rs, t, a, 11, run).faults.wrong_structures;
    a.controller.locked = true;
    const AgentRunResult r = RunAgents(rs, t, a, 11, run);
    const CheckReport rep = CheckHistory(r.history, rs, 600.0);
    EXPECT_TRUE(rep.ok()) << "run " << run << ": " << rep.problems.front();
    locked_wrong += r.faults.wrong_structures;
    locked_stale += r.faults.stale_firings;
    locked_yield += r.run.final_yield;
  }
  EXPECT_GT(plain_wrong, 0u) << "the plain protocol should show the fault here";
  EXPECT_EQ(locked_wrong, 0u);
  EXPECT_EQ(locked_stale, 0u);
  EXPECT_GT(locked_yield, 20u) << "the locked runs assemble";
}

TEST(AgentWorldTest, TheCheckerCatchesABrokenController) {
  const synth::Target t = synth::testing::Named("chain6");
  const synth::Ruleset rs = Rgs(t);
  AgentOptions a;
  a.steps = 20000;
  a.record_history = true;
  ASSERT_TRUE(CheckHistory(RunAgents(rs, t, a, 1, 0).history, rs, 10.0).ok());  // the same run, sound
  a.controller.test_apply_without_acceptance = true;
  const CheckReport rep = CheckHistory(RunAgents(rs, t, a, 1, 0).history, rs, 10.0);
  ASSERT_FALSE(rep.ok());
  // Halves applied on a guessed rule: the labels do not follow the rule
  // agreed with the peer, or the peer never applied its half at all.
  bool guessed = false, one_sided = false;
  for (const std::string& p : rep.problems) {
    guessed |= p.find("are not the rule's") != std::string::npos;
    one_sided |= p.find("but its peer never did") != std::string::npos;
  }
  EXPECT_TRUE(guessed) << rep.problems.front();
  EXPECT_TRUE(one_sided) << rep.problems.front();
}

TEST(AgentWorldTest, SameSeedSameHistory) {
  const synth::Target t = synth::testing::Named("cross6");
  const synth::Ruleset rs = Rgs(t);
  AgentOptions a;
  a.steps = 30000;
  a.record_history = true;
  a.link.delay = *agent::ParseDelay("exp:0.2");
  a.link.loss = 0.1;
  const AgentRunResult x = RunAgents(rs, t, a, 9, 3), y = RunAgents(rs, t, a, 9, 3), z = RunAgents(rs, t, a, 9, 4);
  ASSERT_EQ(x.history.applications.size(), y.history.applications.size());
  for (size_t i = 0; i < x.history.applications.size(); ++i) {
    const Application &p = x.history.applications[i], &q = y.history.applications[i];
    EXPECT_EQ(p.txn, q.txn);
    EXPECT_EQ(p.t_c, q.t_c);
    EXPECT_EQ(p.after_p, q.after_p);
  }
  // Another run index is another random stream: another history.
  const bool same_as_other = x.history.applications.size() == z.history.applications.size() &&
                             x.history.applications.back().t_c == z.history.applications.back().t_c;
  EXPECT_FALSE(same_as_other);
}

TEST(KsTest, DistinguishesAndAgrees) {
  std::vector<double> a, b, c;
  for (int i = 0; i < 200; ++i) {
    a.push_back(i);
    b.push_back(i + 0.5);
    c.push_back(i + 80);
  }
  EXPECT_GT(KolmogorovSmirnov(a, b).p_value, 0.5);
  EXPECT_LT(KolmogorovSmirnov(a, c).p_value, 1e-6);
  EXPECT_NEAR(KolmogorovSmirnov(a, c).d, 0.4, 1e-12);
}

// The schedule's link changes in process: robots 0-5 lose every message
// from the start, so none of them applies a rule while the others build;
// their link restored at 3,000 s, they assemble too.
TEST(AgentWorldTest, AScheduledLinkChangeActsOnTheRobotsItNamesFromItsTime) {
  const synth::Target t = synth::testing::Named("chain4");
  const synth::Ruleset rs = Rgs(t);
  AgentOptions a;
  a.modules = 12;
  a.steps = 20000;
  a.record_history = true;
  agent::Intervention cut;
  cut.kind = agent::Intervention::Kind::kLink;
  cut.robots = *agent::RobotSet::Parse("0-5", a.modules);
  cut.link.loss = 1;
  agent::Intervention back = cut;
  back.at_s = 3000;
  back.kind = agent::Intervention::Kind::kRestoreLink;
  a.interventions = {back, cut};
  const AgentRunResult r = RunAgents(rs, t, a, 3, 0);
  int cut_named = 0, cut_others = 0, after = 0;
  for (const Application& x : r.history.applications) {
    const bool named = x.robot_c <= 5 || (x.robot_p >= 0 && x.robot_p <= 5);
    if (x.t_c < 3000) (named ? cut_named : cut_others) += 1;
    else if (named) ++after;
  }
  EXPECT_EQ(cut_named, 0) << "a rule of a robot whose every message is lost";
  EXPECT_GT(cut_others, 0) << "the robots not named go on";
  EXPECT_GT(after, 0) << "restored, the named robots apply rules again";
  EXPECT_TRUE(CheckHistory(r.history, rs, 400.0).ok());
}

}  // namespace
}  // namespace flotilla::world
