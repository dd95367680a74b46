// Synthesis for any N >= 2, not only the Lily's 4: random trees of modules
// with 2, 3, 5 and 6 connectors, checked by the invariants and the verifier;
// and the chirality checks of spec 7.9.3, exhaustively.
#include <gtest/gtest.h>

#include <random>

#include "synth/invariants.h"
#include "synth/shape_id.h"
#include "synth/synthesis.h"
#include "synth/verify.h"
#include "tests/synth/test_targets.h"
#include "tests/test_sizes.h"

namespace flotilla::synth {
namespace {

using testing::Synth;

// A random tree of `size` modules with N connectors: each new module takes a
// random free slot of a random module with a random slot of its own; layouts
// where modules overlap are rejected by Target::Build and redrawn.
Target RandomSlotTree(int n, int size, uint64_t seed) {
  std::mt19937_64 rng(seed);
  TargetSpec spec;
  spec.name = "n" + std::to_string(n) + "_" + std::to_string(seed);
  spec.connectors = n;
  spec.cells.resize(1);
  std::vector<std::vector<char>> used(1, std::vector<char>(n + 1, 0));
  while (static_cast<int>(spec.cells.size()) < size) {
    const int m = std::uniform_int_distribution<int>(0, static_cast<int>(spec.cells.size()) - 1)(rng);
    const int s = std::uniform_int_distribution<int>(1, n)(rng);
    const int t = std::uniform_int_distribution<int>(1, n)(rng);
    if (used[m][s]) continue;
    TargetSpec trial = spec;
    trial.cells.emplace_back();
    trial.bonds.push_back({m, static_cast<int>(spec.cells.size()), s, t});
    if (!Target::Build(trial).ok()) continue;
    used[m][s] = 1;
    used.emplace_back(n + 1, 0);
    used.back()[t] = 1;
    spec = std::move(trial);
  }
  auto target = Target::Build(spec);
  EXPECT_TRUE(target.ok()) << target.status();
  return std::move(target).value();
}

TEST(GeneralNTest, RandomTreesKeepTheInvariantsAndVerify) {
  const uint64_t seeds = static_cast<uint64_t>(flotilla::testing::Sized(8, 4));  // sizes 3-6 either way
  for (int n : {2, 3, 5, 6}) {
    for (uint64_t seed = 1; seed <= seeds; ++seed) {
      const Target t = RandomSlotTree(n, 3 + static_cast<int>(seed % 4), seed);
      for (int smax : {1, 2, 3}) {
        const Synthesis s = Synth(t, Algorithm::kRgs, smax);
        for (const std::string& v : CheckInvariants(t, s)) ADD_FAILURE() << t.name() << " smax " << smax << ": " << v;
        auto r = Verify(s.ruleset, t, {2 * t.size()});
        ASSERT_TRUE(r.ok()) << r.status();
        EXPECT_TRUE(r->ok()) << t.name() << " smax " << smax << ": " << r->example_deadlock
                             << (r->stable_wrong.empty() ? "" : " stable: " + r->stable_wrong[0]);
      }
    }
  }
}

// Spec 7.9.3: the mirrored ruleset (hop h >= 2 -> N + 2 - h) builds the mirror image.
TEST(ChiralityTest, MirroredL4RulesetBuildsOnlyJ4) {
  const Target l4 = testing::Named("L4");
  const Target j4 = testing::Lattice(testing::kJ4, "J4");
  const Ruleset rs = Synth(l4).ruleset;
  const Ruleset mirrored = Mirrored(rs);
  auto own = Verify(rs, l4, {8});
  ASSERT_TRUE(own.ok());
  EXPECT_TRUE(own->ok()) << own->example_deadlock;
  auto as_j = Verify(mirrored, j4, {8});  // builds J4 to the maximum yield
  ASSERT_TRUE(as_j.ok());
  EXPECT_TRUE(as_j->ok()) << as_j->example_deadlock;
  auto as_l = Verify(mirrored, l4, {8});  // against L4: J4s are stable wrong structures
  ASSERT_TRUE(as_l.ok());
  ASSERT_FALSE(as_l->stable_wrong.empty());
  EXPECT_NE(ShapeIdOf(l4.AsStructure()), ShapeIdOf(j4.AsStructure()));
}

TEST(ChiralityTest, AchiralL5IsBuiltByTheMirroredRulesetToo) {
  const Target l5 = testing::Named("L5");
  auto r = Verify(Mirrored(Synth(l5).ruleset), l5, {10});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->ok()) << r->example_deadlock;
}

}  // namespace
}  // namespace flotilla::synth
