#include <gtest/gtest.h>

#include "synth/rule_text.h"
#include "synth/ruleset.h"

namespace flotilla::synth {
namespace {

Rule R(const char* s, int n = 4) {
  auto r = ParsePaperRule(s, n);
  EXPECT_TRUE(r.ok()) << r.status();
  return *r;
}

TEST(RuleMatchingTest, DimerRuleMatchesTwoIsolatedModulesInBothOrientations) {  // spec 7.2
  Ruleset rs(4, {R("(0,0) (0,0) -> (1,1)-(2,1)")});
  auto m = rs.Find(RuleKind::kLink, {0, 0}, {0, 0});
  ASSERT_EQ(m.size(), 2u);
  EXPECT_NE(m[0].swapped, m[1].swapped);
}

TEST(RuleMatchingTest, AsymmetricRuleMatchesOnlyInOneOrientation) {
  Ruleset rs(4, {R("(1,3) (2,3) -> (4,1)-(3,1)")});
  auto m = rs.Find(RuleKind::kLink, {2, 3}, {1, 3});  // x has (2,3), y has (1,3)
  ASSERT_EQ(m.size(), 1u);
  EXPECT_TRUE(m[0].swapped);  // orientation "-": x receives (3,1), y (4,1)
  const Rule& r = rs.rule(m[0].rule);
  EXPECT_EQ(r.rhs[m[0].swapped ? 1 : 0], (RelLabel{3, 1}));
  EXPECT_EQ(r.rhs[m[0].swapped ? 0 : 1], (RelLabel{4, 1}));
  EXPECT_TRUE(rs.Find(RuleKind::kLink, {1, 3}, {1, 3}).empty());
  EXPECT_TRUE(rs.Find(RuleKind::kUpdate, {2, 3}, {1, 3}).empty());
}

TEST(RuleMatchingTest, IdenticalLeftSidesAllMatch) {
  Ruleset rs(4, {R("(0,0) (0,0) -> (1,1)-(2,1)"), R("(0,0) (0,0) -> (3,1)-(4,1)")});
  EXPECT_EQ(rs.Find(RuleKind::kLink, {0, 0}, {0, 0}).size(), 4u);
}

TEST(RuleIdentityTest, OrientationDoesNotMatter) {
  EXPECT_EQ(KeyOf(R("(1,3) (2,3) -> (4,1)-(3,1)")), KeyOf(R("(2,3) (1,3) -> (3,1)-(4,1)")));
  EXPECT_NE(KeyOf(R("(1,3) (2,3) -> (4,1)-(3,1)")), KeyOf(R("(1,3) (2,3) -> (3,1)-(4,1)")));
  EXPECT_NE(KeyOf(R("(1,1)-(2,1) -> (3,1)-(4,1)")), KeyOf(R("(1,1)-(2,1) -> (3,1) (4,1)")));
}

TEST(RuleTextTest, PrintsInPaperNotationSorted) {
  EXPECT_EQ(ToString(R("(2,3) (1,3) -> (3,1)-(4,1)"), 4), "(1,3) (2,3) -> (4,1)-(3,1)");
  EXPECT_EQ(ToString(R("5-7 -> 3 4", 0), 0), "5-7 -> 3 4");
  EXPECT_EQ(ToString(R("3-1 -> 5-6", 0), 0), "1-3 -> 6-5");
}

TEST(RuleTextTest, RejectsMalformedRules) {
  EXPECT_FALSE(ParsePaperRule("(0,0) (0,0) -> (1,1) (2,1)", 4).ok());  // link that bonds nothing
  EXPECT_FALSE(ParsePaperRule("(0,0) (0,0) => (1,1)-(2,1)", 4).ok());
  EXPECT_FALSE(ParsePaperRule("(0,0 (0,0) -> (1,1)-(2,1)", 4).ok());
  EXPECT_FALSE(ParsePaperRule("(0,0) (0,0) -> (1,1)-(2,1) x", 4).ok());
}

TEST(RulesetTest, EqualAndIsomorphic) {
  Ruleset a(0, {R("0 0 -> 1-2", 0), R("1 2 -> 4-3", 0), R("1-3 -> 6-5", 0)});
  Ruleset b(0, {R("1 2 -> 4-3", 0), R("0 0 -> 1-2", 0), R("3-1 -> 5-6", 0)});
  Ruleset c(0, {R("0 0 -> 7-8", 0), R("7 8 -> 4-3", 0), R("7-3 -> 6-5", 0)});
  Ruleset d(0, {R("0 0 -> 7-8", 0), R("7 8 -> 4-3", 0), R("8-3 -> 6-5", 0)});
  EXPECT_TRUE(Equal(a, b));
  EXPECT_FALSE(Equal(a, c));
  EXPECT_TRUE(Isomorphic(a, c));
  EXPECT_FALSE(Isomorphic(a, d));
}

}  // namespace
}  // namespace flotilla::synth
