// The agent level against the microscopic model, as distributions: a
// statistical test (label `statistical`), too slow under the sanitizers to
// be worth what it checks there (the sanitizer build runs the rest of the
// agent level).
#include <gtest/gtest.h>

#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"
#include "world/agent_world.h"
#include "world/ensemble.h"
#include "world/yield_stats.h"

namespace flotilla::world {
namespace {

synth::Ruleset Rgs(const synth::Target& t) {
  synth::SynthOptions o;
  auto s = synth::Synthesize(t, o);
  EXPECT_TRUE(s.ok());
  return s->ruleset;
}

// With zero delay and no loss the agent level is the microscopic model: the
// number of formation events needed to reach the maximum yield has the same
// distribution (two-sample KS at the 1 % level, 200 runs each, fixed seeds).
TEST(AgentWorldTest, ZeroDelayMatchesTheMicroscopicModel) {
  for (const char* name : {"chain6", "cross6"}) {
    const synth::Target t = synth::testing::Named(name);
    const synth::Ruleset rs = Rgs(t);
    MicroOptions m;
    m.steps = 400000;
    m.sample_every = 1000;
    m.stop_at_yield = 4;
    AgentOptions a;
    a.steps = m.steps;
    a.sample_every = m.sample_every;
    a.stop_at_yield = 4;
    const Ensemble micro = RunEnsemble(rs, t, m, {200, 0, 11});
    const Ensemble agents = RunEnsemble([&](uint64_t i) { return RunAgents(rs, t, a, 12, i).run; }, {200, 0, 12});
    std::vector<double> lm, la, sm, sa;
    for (const RunResult& r : micro.runs) {
      if (r.links_at_max_yield >= 0) lm.push_back(static_cast<double>(r.links_at_max_yield));
      if (r.max_yield_step >= 0) sm.push_back(static_cast<double>(r.max_yield_step));
    }
    for (const RunResult& r : agents.runs) {
      if (r.links_at_max_yield >= 0) la.push_back(static_cast<double>(r.links_at_max_yield));
      if (r.max_yield_step >= 0) sa.push_back(static_cast<double>(r.max_yield_step));
    }
    ASSERT_GE(lm.size(), 190u) << name;
    ASSERT_GE(la.size(), 190u) << name;
    const KsResult links = KolmogorovSmirnov(lm, la), steps = KolmogorovSmirnov(sm, sa);
    EXPECT_GT(links.p_value, 0.01) << name << ": formation events to maximum yield, D = " << links.d;
    EXPECT_GT(steps.p_value, 0.01) << name << ": encounters to maximum yield, D = " << steps.d;
  }
}

}  // namespace
}  // namespace flotilla::world
