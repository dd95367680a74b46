// The microscopic model against docs/grammar.md §7.9: never a wrong structure,
// chirality, eventual maximum yield, the paper's comparison, stability of
// finished targets, and determinism (whatever the thread count).
#include <gtest/gtest.h>

#include "synth/random_tree.h"
#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"
#include "world/ensemble.h"
#include "world/yield_stats.h"

namespace flotilla::world {
namespace {

using synth::Algorithm;

synth::Ruleset Synth(const synth::Target& t, Algorithm a, int smax = 2) {
  synth::SynthOptions o;
  o.algorithm = a;
  o.smax = smax;
  auto s = synth::Synthesize(t, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return s->ruleset;
}

EnsembleSummary Simulate(const synth::Ruleset& rs, const synth::Target& t, int modules, int runs, uint64_t steps,
                         MicroMode mode = MicroMode::kPair, uint64_t sample_every = 0, int threads = 0,
                         uint64_t seed = 7) {
  MicroOptions m;
  m.modules = modules;
  m.mode = mode;
  m.steps = steps;
  m.sample_every = sample_every ? sample_every : steps;
  EnsembleOptions e;
  e.runs = runs;
  e.threads = threads;
  e.seed = seed;
  const Ensemble ens = RunEnsemble(rs, t, m, e);
  for (const RunResult& r : ens.runs) EXPECT_TRUE(r.status.ok()) << r.status;
  return Summarize(ens, m, t.size());
}

// The mean yield at `step` (a sample step).
double MeanAt(const EnsembleSummary& s, uint64_t step) {
  for (const YieldPoint& p : s.curve) {
    if (p.step == step) return p.yield.mean;
  }
  ADD_FAILURE() << "no sample at step " << step;
  return -1;
}

// 7.9.2 and 7.9.6: no component larger than the target, none of its size with
// another shape (checked at every link, not only every 100 steps), and no
// bond of a finished target ever undone.
TEST(MicroscopicTest, NeverAWrongStructureAndFinishedTargetsStay) {
  for (const char* name : {"chain4", "chain6", "chain10", "cross6", "L4", "L5", "tripod7", "plus9"}) {
    const synth::Target t = synth::testing::Named(name);
    for (Algorithm a : {Algorithm::kRgs, Algorithm::kLinchpin, Algorithm::kSingleton}) {
      const EnsembleSummary s = Simulate(Synth(t, a), t, 3 * t.size(), 4, 30000);
      EXPECT_EQ(s.wrong_structures, 0u) << name << " " << synth::NameOf(a);
      // Singleton's finished branching targets keep an applicable unlink (docs/deviations.md).
      if (a != Algorithm::kSingleton) {
        EXPECT_EQ(s.targets_broken, 0u) << name << " " << synth::NameOf(a);
      }
    }
  }
}

TEST(MicroscopicTest, NeverAWrongStructureOnRandomTrees) {
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    const synth::Target t = synth::RandomTree(4 + static_cast<int>(seed % 8), seed);
    for (int smax : {2, 3}) {
      const EnsembleSummary s = Simulate(Synth(t, Algorithm::kRgs, smax), t, 3 * t.size(), 2, 30000,
                                         seed % 2 ? MicroMode::kPair : MicroMode::kPwEdge);
      EXPECT_EQ(s.wrong_structures, 0u) << t.name() << " smax " << smax;
      EXPECT_EQ(s.targets_broken, 0u) << t.name() << " smax " << smax;
    }
  }
}

// 7.9.3: the mirrored ruleset builds the mirror image.
TEST(MicroscopicTest, Chirality) {
  const synth::Target l4 = synth::testing::Named("L4");
  const synth::Target j4 = synth::testing::Lattice(synth::testing::kJ4, "J4");
  const synth::Ruleset rs = Synth(l4, Algorithm::kRgs), mirrored = synth::Mirrored(rs);
  const EnsembleSummary own = Simulate(rs, l4, 16, 10, 100000);
  EXPECT_EQ(own.wrong_structures, 0u);
  EXPECT_GE(MeanAt(own, 100000), 3.9);
  const EnsembleSummary as_j = Simulate(mirrored, j4, 16, 10, 100000);
  EXPECT_EQ(as_j.wrong_structures, 0u);
  EXPECT_GE(MeanAt(as_j, 100000), 3.9);  // 4 copies of J4 out of 16 modules
  EXPECT_GT(Simulate(mirrored, l4, 16, 2, 100000).wrong_structures, 0u);  // trips check 2
  const synth::Target l5 = synth::testing::Named("L5");
  const EnsembleSummary l5m = Simulate(synth::Mirrored(Synth(l5, Algorithm::kRgs)), l5, 20, 4, 100000);
  EXPECT_EQ(l5m.wrong_structures, 0u);  // achiral: either hand has L5's identifier
  EXPECT_GT(MeanAt(l5m, 100000), 3.0);
}

// 7.9.4: RGS (S_max 2), pair mode, p_rev 0.01, 4|V| modules, 20 runs.
TEST(MicroscopicTest, EventualMaximumYield) {
  struct Case {
    const char* name;
    double threshold;
    uint64_t steps;
  };
  for (const Case& c : {Case{"chain4", 3.9, 100000}, Case{"L4", 3.9, 100000}, Case{"chain6", 3.9, 100000},
                        Case{"L5", 3.9, 100000}, Case{"cross6", 3.6, 100000}, Case{"tripod7", 3.6, 100000},
                        Case{"plus9", 2.8, 100000}, Case{"chain10", 3.4, 300000}}) {
    const synth::Target t = synth::testing::Named(c.name);
    const EnsembleSummary s = Simulate(Synth(t, Algorithm::kRgs), t, 4 * t.size(), 20, c.steps);
    EXPECT_GE(MeanAt(s, c.steps), c.threshold) << c.name;
  }
}

// 7.9.5: 24 modules, pair mode, 100 runs: RGS ahead of Linchpin.
TEST(MicroscopicTest, PaperComparison) {
  struct Case {
    const char* name;
    double lead, final;
  };
  for (const Case& c : {Case{"chain6", 0.5, 3.9}, Case{"cross6", 0.3, 3.8}}) {
    const synth::Target t = synth::testing::Named(c.name);
    const EnsembleSummary rgs = Simulate(Synth(t, Algorithm::kRgs), t, 24, 100, 100000, MicroMode::kPair, 5000);
    const EnsembleSummary lp = Simulate(Synth(t, Algorithm::kLinchpin), t, 24, 100, 100000, MicroMode::kPair, 5000);
    EXPECT_GE(MeanAt(rgs, 45000) - MeanAt(lp, 45000), c.lead) << c.name;
    EXPECT_GE(MeanAt(rgs, 100000), c.final) << c.name;
  }
}

// RGS stays ahead of Linchpin in the other encounter modes too (spec 6.5).
TEST(MicroscopicTest, OtherModesKeepTheOrdering) {
  const synth::Target t = synth::testing::Named("chain6");
  for (MicroMode m : {MicroMode::kPwEdge, MicroMode::kPwSweep}) {
    const EnsembleSummary rgs = Simulate(Synth(t, Algorithm::kRgs), t, 24, 40, 10000, m);
    const EnsembleSummary lp = Simulate(Synth(t, Algorithm::kLinchpin), t, 24, 40, 10000, m);
    EXPECT_GT(MeanAt(rgs, 10000), MeanAt(lp, 10000)) << NameOf(m);
    EXPECT_EQ(rgs.wrong_structures + lp.wrong_structures, 0u);
  }
}

// 7.9.7: a run is a pure function of its seed, whatever the thread count.
TEST(MicroscopicTest, DeterministicAcrossThreadCounts) {
  const synth::Target t = synth::testing::Named("cross6");
  const synth::Ruleset rs = Synth(t, Algorithm::kRgs);
  MicroOptions m;
  m.steps = 20000;
  m.sample_every = 100;
  EnsembleOptions one{12, 1, 99}, two{12, 2, 99};
  const Ensemble a = RunEnsemble(rs, t, m, one), b = RunEnsemble(rs, t, m, two);
  ASSERT_EQ(a.runs.size(), b.runs.size());
  for (size_t i = 0; i < a.runs.size(); ++i) {
    EXPECT_EQ(a.runs[i].yield, b.runs[i].yield) << "run " << i;
    EXPECT_EQ(a.runs[i].counters.links, b.runs[i].counters.links);
    EXPECT_EQ(a.runs[i].null_steps, b.runs[i].null_steps);
  }
  EnsembleOptions other{12, 2, 100};
  const Ensemble c = RunEnsemble(rs, t, m, other);
  bool differs = false;
  for (size_t i = 0; i < c.runs.size(); ++i) differs |= c.runs[i].yield != a.runs[i].yield;
  EXPECT_TRUE(differs) << "another seed should give other runs";
}

TEST(MicroscopicTest, InterruptedEnsembleKeepsFinishedRuns) {
  const synth::Target t = synth::testing::Named("chain6");
  std::atomic<bool> stop{true};
  MicroOptions m;
  const Ensemble e = RunEnsemble(Synth(t, Algorithm::kRgs), t, m, {8, 2, 1}, &stop);
  EXPECT_TRUE(e.interrupted);
  EXPECT_LT(e.runs.size(), 8u);
}

TEST(YieldStatsTest, QuantilesInterpolate) {
  std::vector<double> v{4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(Quantile(v, 0.0), 1);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile(v, 1.0), 4);
  const Distribution d = Describe({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(d.mean, 2.5);
  EXPECT_NEAR(d.sd, 1.2909944, 1e-6);
  EXPECT_NEAR(d.q10, 1.3, 1e-12);
}

}  // namespace
}  // namespace flotilla::world

namespace flotilla::world {
namespace {

// Spec 1.6's alternative, reverse updates at p_rev instead of instantly, is
// claimed to only lengthen transients. It does more: between an unlink and
// its reverse updates a forward rule can fire on the half-reverted piece (on
// the chain, the finishing join on a 4-chain whose far end still carries its
// final label), stranding a piece that no rule can change. Still never a
// wrong structure.
TEST(MicroscopicTest, ReverseUpdatesAtPRevCanStrandPieces) {
  const synth::Target t = synth::testing::Named("chain6");
  synth::SynthOptions so;
  const synth::Ruleset rs = synth::Synthesize(t, so)->ruleset;
  MicroOptions m;
  m.steps = 400000;
  m.sample_every = 100000;
  m.reverse_updates_with_p_rev = true;
  const Ensemble e = RunEnsemble(rs, t, m, {20, 0, 3});
  int stranded = 0;
  for (const RunResult& r : e.runs) {
    EXPECT_EQ(r.counters.wrong_structures, 0u);
    EXPECT_EQ(r.counters.targets_broken, 0u);
    stranded += r.final_yield < 4 && r.yield[1] == r.yield.back();  // no progress in 300,000 steps
  }
  EXPECT_GT(stranded, 0);
  m.reverse_updates_with_p_rev = false;  // instant reverse updates: every run completes
  for (const RunResult& r : RunEnsemble(rs, t, m, {20, 0, 3}).runs) EXPECT_EQ(r.final_yield, 4);
}

}  // namespace
}  // namespace flotilla::world
