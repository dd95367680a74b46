// The microscopic model's speed. Prints figures; asserts nothing.
//   1. encounters per second for 24, 1,000 and 10,000 modules (RGS, chain of
//      6, pair mode), with the step-by-step sampler and the rejection-free
//      one, beside a bare loop that only draws the pairs and looks up their
//      components, in the same process: the ratio is what the model costs
//      per encounter over the floor;
//   2. the paper's full microscopic experiment (chain and cross, RGS and
//      Linchpin, 100 runs of 10^5 steps each, every core), with each sampler;
//   3. 10,000 modules to 95 % of the maximum yield (1,583 of 1,666 chains),
//      with each sampler (pair mode: 10^8 encounters, 10^10 rejection-free).
//
//   build/default/tests/bench/micro_bench
#include <chrono>
#include <cstdio>

#include "synth/random_tree.h"
#include "synth/synthesis.h"
#include "world/ensemble.h"
#include "agent/rng.h"
#include "world/swarm_state.h"

namespace {

using Clock = std::chrono::steady_clock;
using flotilla::synth::Algorithm;

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

flotilla::synth::Target Lattice(std::vector<std::pair<int, int>> cells, const char* name) {
  return flotilla::synth::LatticeTree(cells, name).value();
}

flotilla::synth::Ruleset Synth(const flotilla::synth::Target& t, Algorithm a) {
  flotilla::synth::SynthOptions o;
  o.algorithm = a;
  return flotilla::synth::Synthesize(t, o)->ruleset;
}

}  // namespace

int main() {
  using namespace flotilla;
  const synth::Target chain = Lattice({{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 0}}, "chain6");
  const synth::Target cross = Lattice({{0, 1}, {-1, 0}, {0, 0}, {1, 0}, {0, -1}, {0, -2}}, "cross6");
  const synth::Ruleset chain_rgs = Synth(chain, Algorithm::kRgs);

  std::printf("1. encounters per second (pair mode, RGS chain6, one core)\n");
  std::printf("%8s %14s %14s %16s %8s %8s\n", "modules", "steps /s", "events /s", "bare draws /s", "ratio",
              "events");
  for (int modules : {24, 1000, 10000}) {
    const uint64_t steps = 4'000'000;
    world::MicroOptions m;
    m.modules = modules;
    m.steps = steps;
    m.sample_every = steps;
    auto t0 = Clock::now();
    const world::RunResult r = world::RunMicroscopic(chain_rgs, chain, m, 1, 0);
    const double model = static_cast<double>(r.steps) / Since(t0);
    m.sampler = world::MicroSampler::kEvents;
    t0 = Clock::now();
    const world::RunResult e = world::RunMicroscopic(chain_rgs, chain, m, 1, 0);
    const double events = static_cast<double>(e.steps) / Since(t0);
    // The floor: the same pair draws and component lookups, nothing else.
    world::SwarmState state(chain_rgs, chain, modules);
    Rng rng(1);
    uint64_t same = 0;
    t0 = Clock::now();
    for (uint64_t i = 0; i < steps; ++i) {
      const int x = static_cast<int>(rng.Below(modules));
      int y = static_cast<int>(rng.Below(modules - 1));
      if (y >= x) ++y;
      same += state.component(x) == state.component(y);
    }
    const double bare = static_cast<double>(steps) / Since(t0);
    std::printf("%8d %14.3g %14.3g %16.3g %7.1fx %7.2fx   (same-component draws: %llu)\n", modules, model, events,
                bare, bare / model, bare / events, static_cast<unsigned long long>(same));
  }

  std::printf("\n2. the paper's experiment: 2 targets x 2 rulesets x 100 runs x 10^5 steps, every core\n");
  double experiment[2] = {0, 0};
  for (world::MicroSampler sampler : {world::MicroSampler::kSteps, world::MicroSampler::kEvents}) {
    world::MicroOptions m;
    m.steps = 100000;
    m.sample_every = 500;
    m.sampler = sampler;
    const auto t0 = Clock::now();
    double check = 0;
    for (const synth::Target* t : {&chain, &cross}) {
      for (Algorithm a : {Algorithm::kRgs, Algorithm::kLinchpin}) {
        const world::Ensemble e = world::RunEnsemble(Synth(*t, a), *t, m, {100, 0, 1});
        for (const auto& r : e.runs) check += r.yield.back();
      }
    }
    experiment[sampler == world::MicroSampler::kEvents] = Since(t0);
    std::printf("   %-6s wall time %.3f s (mean final yield over the four: %.2f)\n", world::NameOf(sampler).data(),
                Since(t0), check / 400);
  }
  std::printf("   the rejection-free sampler in %.3g of the step-by-step one's time\n", experiment[1] / experiment[0]);

  std::printf("\n3. 10,000 modules to 95 %% of the maximum yield (1,583 of 1,666 chains), one core\n");
  for (auto [mode, sampler] : {std::pair{world::MicroMode::kPwEdge, world::MicroSampler::kSteps},
                               std::pair{world::MicroMode::kPwEdge, world::MicroSampler::kEvents},
                               std::pair{world::MicroMode::kPair, world::MicroSampler::kSteps},
                               std::pair{world::MicroMode::kPair, world::MicroSampler::kEvents}}) {
    world::MicroOptions m;
    m.modules = 10000;
    m.mode = mode;
    m.sampler = sampler;
    // Pair mode stalls near 74 % in 10^8 encounters (an unlink needs its one
    // bonded pair drawn); the rejection-free sampler is given 10^10.
    m.steps = mode == world::MicroMode::kPair ? (sampler == world::MicroSampler::kEvents ? 10'000'000'000 : 100'000'000)
                                              : 200'000'000;
    m.sample_every = m.steps;
    m.stop_at_yield = 1583;
    const auto t0 = Clock::now();
    const world::RunResult r = world::RunMicroscopic(chain_rgs, chain, m, 1, 0);
    std::printf("   %-8s %-6s %s after %llu steps, %.2f s (yield %d)\n", world::NameOf(mode).data(),
                world::NameOf(sampler).data(),
                r.final_yield >= 1583 ? "reached" : "NOT reached", static_cast<unsigned long long>(r.steps),
                Since(t0), r.final_yield);
  }
  return 0;
}
