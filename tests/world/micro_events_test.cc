// The rejection-free sampler against the step-by-step one: the same law, by
// Kolmogorov-Smirnov on every run's final yield, first target, links,
// unlinks, updates and eventful encounters, for the targets and rulesets the
// tests use, at every mode; and what only it can do (the budget skipped at
// once, the step count kept). Both samplers are seeded: each comparison has
// one outcome.
#include <gtest/gtest.h>

#include <functional>

#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"
#include "tests/test_sizes.h"
#include "world/ensemble.h"
#include "world/yield_stats.h"

namespace flotilla::world {
namespace {

using synth::Algorithm;

// Many comparisons: each at 1e-4, so that one law drawn twice passes them
// all (a wrong chance anywhere moves p to nothing).
constexpr double kLawAlpha = 1e-4;

synth::Ruleset LawRules(const synth::Target& t, Algorithm a) {
  synth::SynthOptions o;
  o.algorithm = a;
  auto s = synth::Synthesize(t, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return s->ruleset;
}

Ensemble SamplerRuns(const synth::Ruleset& rs, const synth::Target& t, MicroOptions m, MicroSampler sampler,
              uint64_t seed, int runs = testing::Sized(200, 60)) {
  m.sampler = sampler;
  const Ensemble e = RunEnsemble(rs, t, m, EnsembleOptions{runs, 0, seed});
  for (const RunResult& r : e.runs) EXPECT_TRUE(r.status.ok()) << r.status;
  return e;
}

std::vector<double> PerRun(const Ensemble& e, const std::function<double(const RunResult&)>& f) {
  std::vector<double> v;
  for (const RunResult& r : e.runs) v.push_back(f(r));
  return v;
}

// Every statistic of the two ensembles, by KS.
void ExpectSameLaw(const Ensemble& steps, const Ensemble& events, const std::string& what) {
  const std::vector<std::pair<const char*, std::function<double(const RunResult&)>>> stats = {
      {"final yield", [](const RunResult& r) { return r.final_yield; }},
      {"first target", [](const RunResult& r) { return static_cast<double>(r.first_target_step); }},
      {"maximum yield", [](const RunResult& r) { return static_cast<double>(r.max_yield_step); }},
      {"links", [](const RunResult& r) { return static_cast<double>(r.counters.links); }},
      {"unlinks", [](const RunResult& r) { return static_cast<double>(r.counters.unlinks); }},
      {"updates", [](const RunResult& r) { return static_cast<double>(r.counters.updates); }},
      {"geometry rejects", [](const RunResult& r) { return static_cast<double>(r.counters.geometry_rejects); }},
      {"eventful encounters", [](const RunResult& r) { return static_cast<double>(r.steps - r.null_steps); }},
  };
  for (const auto& [name, f] : stats) {
    const KsResult ks = KolmogorovSmirnov(PerRun(steps, f), PerRun(events, f));
    EXPECT_GT(ks.p_value, kLawAlpha) << what << ": " << name << " differs (D " << ks.d << ")";
  }
}

TEST(MicroEventsTest, TheSameLawAsTheStepByStepSamplerForEveryTargetRulesetAndMode) {
  for (const char* name : {"chain4", "chain6", "cross6", "L5", "tripod7"}) {
    const synth::Target t = synth::testing::Named(name);
    for (Algorithm a : {Algorithm::kRgs, Algorithm::kGs, Algorithm::kLinchpin, Algorithm::kSingleton}) {
      const synth::Ruleset rs = LawRules(t, a);
      for (MicroMode mode : {MicroMode::kPair, MicroMode::kPwEdge, MicroMode::kPwSweep}) {
        MicroOptions m;
        m.modules = 2 * t.size() + 1;
        m.mode = mode;
        m.steps = 4000;
        m.sample_every = 4000;
        const std::string what = std::string(name) + " " + std::string(synth::NameOf(a)) + " " +
                                 std::string(NameOf(mode));
        ExpectSameLaw(SamplerRuns(rs, t, m, MicroSampler::kSteps, 11), SamplerRuns(rs, t, m, MicroSampler::kEvents, 12), what);
      }
    }
  }
}

// Reverse updates at encounters (spec 1.6's alternative), an unlink chance
// of one half, and the paper's swarm of 24: the thinnings and the weights
// of bonds at work.
TEST(MicroEventsTest, TheSameLawWithReverseUpdatesAtEncountersAndAHighUnlinkChance) {
  const synth::Target t = synth::testing::Named("chain6");
  const synth::Ruleset rs = LawRules(t, Algorithm::kRgs);
  for (MicroMode mode : {MicroMode::kPair, MicroMode::kPwEdge, MicroMode::kPwSweep}) {
    MicroOptions m;
    m.modules = 24;
    m.mode = mode;
    m.steps = 3000;
    m.sample_every = 3000;
    m.p_rev = 0.5;
    m.reverse_updates_with_p_rev = true;
    ExpectSameLaw(SamplerRuns(rs, t, m, MicroSampler::kSteps, 21), SamplerRuns(rs, t, m, MicroSampler::kEvents, 22),
                  std::string("chain6 rgs p_rev 0.5 ") + std::string(NameOf(mode)));
  }
}

// The yield curve at every sample: the mean at each within the two
// ensembles' noise (a skip that misplaced the samples would shift it).
TEST(MicroEventsTest, TheYieldCurveIsTheSame) {
  const synth::Target t = synth::testing::Named("chain6");
  const synth::Ruleset rs = LawRules(t, Algorithm::kRgs);
  MicroOptions m;
  m.modules = 24;
  m.steps = 20000;
  m.sample_every = 500;
  const Ensemble a = SamplerRuns(rs, t, m, MicroSampler::kSteps, 31), b = SamplerRuns(rs, t, m, MicroSampler::kEvents, 32);
  ASSERT_EQ(a.runs[0].yield.size(), 41u);
  for (size_t k = 0; k < a.runs[0].yield.size(); ++k) {
    ASSERT_EQ(b.runs[0].yield.size(), a.runs[0].yield.size());
    const auto at = [k](const RunResult& r) { return static_cast<double>(r.yield[k]); };
    const KsResult ks = KolmogorovSmirnov(PerRun(a, at), PerRun(b, at));
    EXPECT_GT(ks.p_value, kLawAlpha) << "the yield at step " << k * 500;
  }
}

// A run whose swarm can do nothing more ends at once with every step
// counted, its samples the last yield; a stop at a yield stops at the
// encounter that reached it; one seed gives one run.
TEST(MicroEventsTest, AStillSwarmSkipsToTheEndAndStopsWhereTheStepsWould) {
  const synth::Target t = synth::testing::Named("chain4");
  const synth::Ruleset rs = LawRules(t, Algorithm::kRgs);
  MicroOptions m;
  m.modules = 8;
  m.steps = 1'000'000'000'000;  // a trillion encounters: only the eventful are simulated
  m.sample_every = m.steps / 4;
  m.sampler = MicroSampler::kEvents;
  const RunResult r = RunMicroscopic(rs, t, m, 5, 0);
  ASSERT_TRUE(r.status.ok()) << r.status;
  EXPECT_EQ(r.steps, m.steps);
  EXPECT_EQ(r.final_yield, 2);
  EXPECT_EQ(r.yield.size(), 5u);
  EXPECT_EQ(r.yield.back(), 2);
  EXPECT_GT(r.null_steps, m.steps - 1000);
  m.stop_at_yield = 1;
  const RunResult stopped = RunMicroscopic(rs, t, m, 5, 1);
  EXPECT_EQ(stopped.final_yield, 1);
  EXPECT_EQ(static_cast<int64_t>(stopped.steps), stopped.first_target_step);
  const RunResult again = RunMicroscopic(rs, t, m, 5, 1);
  EXPECT_EQ(again.steps, stopped.steps);
  EXPECT_EQ(again.counters.links, stopped.counters.links);
}

}  // namespace
}  // namespace flotilla::world
