// Invariants I1-I7 (docs/grammar.md §3.9) on every shipped target and on random
// lattice trees (7.9.1), for RGS at S_max 1..5 and for the baselines.
#include "synth/invariants.h"

#include <gtest/gtest.h>

#include "synth/random_tree.h"
#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"

namespace flotilla::synth {
namespace {

void ExpectInvariants(const Target& t, Algorithm a, int smax) {
  SynthOptions o;
  o.algorithm = a;
  o.smax = smax;
  o.record_trace = true;
  auto s = Synthesize(t, o);
  ASSERT_TRUE(s.ok()) << s.status();
  for (const std::string& v : CheckInvariants(t, *s)) {
    ADD_FAILURE() << t.name() << " " << NameOf(a) << " smax " << smax << ": " << v << "\n"
                  << ToPaperString(s->ruleset);
  }
}

TEST(InvariantsTest, SpecTargets) {
  for (const char* name : {"chain4", "chain6", "chain10", "cross6", "L4", "L5", "tripod7", "plus9", "abs4", "abs6",
                           "abs10"}) {
    const Target t = testing::Named(name);
    for (int smax = 1; smax <= 4; ++smax) ExpectInvariants(t, Algorithm::kRgs, smax);
    ExpectInvariants(t, Algorithm::kLinchpin, 1);
  }
  // Singleton is stable only on unbranched targets (see counts_test.cc).
  for (const char* name : {"chain4", "chain6", "chain10", "L4", "L5", "abs6"}) {
    ExpectInvariants(testing::Named(name), Algorithm::kSingleton, 1);
  }
}

TEST(InvariantsTest, P3RegressionTree) {  // spec 7.9.1: without P3, depth 4 != schedule 5
  auto t = LatticeTree({{0, 0}, {0, 1}, {-1, 1}, {1, 0}, {2, 0}, {0, -1}, {0, 2}, {2, 1}, {3, 1}, {0, -2}});
  ASSERT_TRUE(t.ok()) << t.status();
  ExpectInvariants(*t, Algorithm::kRgs, 2);
}

TEST(InvariantsTest, ThreeHundredRandomTrees) {
  int cases = 0;
  for (uint64_t seed = 1; seed <= 300; ++seed) {
    const int size = 4 + static_cast<int>(seed % 8);  // 4..11 modules
    const Target t = RandomTree(size, seed);
    for (int smax = 1; smax <= 5; ++smax) {
      ExpectInvariants(t, Algorithm::kRgs, smax);
      ++cases;
    }
  }
  EXPECT_EQ(cases, 1500);
}

TEST(InvariantsTest, RandomTreesLinchpin) {
  for (uint64_t seed = 1; seed <= 300; ++seed) {
    ExpectInvariants(RandomTree(4 + static_cast<int>(seed % 8), seed), Algorithm::kLinchpin, 1);
  }
}

}  // namespace
}  // namespace flotilla::synth
