// The agent level's speed. Prints figures; asserts nothing.
//   1. controller events per second: two controllers linking and updating
//      back to back, no world, beside the microscopic model's encounters in
//      the same process (the floor the agent level adds its messages to);
//   2. virtual-time speed (simulated seconds per wall second) for 24, 1,000
//      and 10,000 robots at the paper's rates: a link encounter every ~30 s
//      per robot, hop delay 0.1 s (updates well under a second).
//
//   build/default/tests/bench/agent_bench
#include <chrono>
#include <cstdio>

#include "agent/controller.h"
#include "synth/random_tree.h"
#include "synth/synthesis.h"
#include "world/agent_world.h"
#include "world/microscopic.h"

namespace {
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
}  // namespace

int main() {
  using namespace flotilla;
  const synth::Target chain = synth::LatticeTree({{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 0}}, "chain6").value();
  synth::SynthOptions so;
  const synth::Ruleset rs = synth::Synthesize(chain, so)->ruleset;

  std::printf("1. controller events per second (one core)\n");
  {
    // Two robots meet, link as a dimer, and the world lets go again: every
    // message is one event for the receiving controller.
    const int rounds = 200000;
    uint64_t events = 0;
    const auto t0 = Clock::now();
    for (int i = 0; i < rounds; ++i) {
      agent::Controller lo(1, rs, {}, i), hi(2, rs, {}, i);
      agent::Effects a, b;
      lo.OnContact(3, 2, 1, a);
      hi.OnContact(1, 1, 3, b);
      events += 2;
      for (int k = 0; k < 8 && (!a.sends.empty() || !b.sends.empty()); ++k) {
        agent::Effects na, nb;
        for (const auto& s : a.sends) hi.OnMessage(1, s.msg, nb), ++events;
        for (const auto& s : b.sends) lo.OnMessage(3, s.msg, na), ++events;
        a = na;
        b = nb;
      }
    }
    const double per_s = static_cast<double>(events) / Since(t0);
    world::MicroOptions m;
    m.steps = 4'000'000;
    m.sample_every = m.steps;
    const auto t1 = Clock::now();
    world::RunMicroscopic(rs, chain, m, 1, 0);
    const double enc = static_cast<double>(m.steps) / Since(t1);
    std::printf("   %.3g controller events/s; microscopic encounters/s in the same run: %.3g (ratio %.2f)\n", per_s,
                enc, enc / per_s);
  }

  std::printf("\n2. virtual-time speed at the paper's rates (one core)\n");
  std::printf("%8s %14s %12s %14s %12s\n", "robots", "encounters", "sim time s", "wall s", "x real time");
  for (int robots : {24, 1000, 10000}) {
    world::AgentOptions a;
    a.modules = robots;
    a.encounter_rate_hz = robots / 30.0 / 2;  // each robot in one encounter per 30 s
    a.link.delay = {agent::DelaySpec::Kind::kConstant, 0.1, 0, {}};
    a.steps = robots == 24 ? 200000 : 400000;
    a.sample_every = a.steps;
    const auto t0 = Clock::now();
    const world::AgentRunResult r = world::RunAgents(rs, chain, a, 1, 0);
    const double wall = Since(t0);
    std::printf("%8d %14llu %12.0f %14.2f %12.0f   (yield %d of %d)\n", robots,
                static_cast<unsigned long long>(r.run.steps), r.end_time_s, wall, r.end_time_s / wall,
                r.run.final_yield, robots / 6);
  }
  return 0;
}
