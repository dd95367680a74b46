// The exact expected outputs of docs/grammar.md §7.3-7.6 and 4.1-4.3, compared as
// data (multisets of rules), never as strings.
#include <gtest/gtest.h>

#include "synth/analysis.h"
#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"

namespace flotilla::synth {
namespace {

using testing::Named;
using testing::Rules;
using testing::Synth;

void ExpectRules(const Synthesis& s, const Ruleset& expected) {
  EXPECT_TRUE(Equal(s.ruleset, expected)) << "got:\n"
                                          << ToPaperString(s.ruleset) << "expected:\n"
                                          << ToPaperString(expected);
}

std::vector<uint32_t> FinalA(const Synthesis& s) {
  std::vector<uint32_t> out;
  for (const Label& l : s.final_labels) out.push_back(l.a);
  return out;
}

void ExpectSteps(const Synthesis& s, const Target& t, int steps) {
  const Analysis a = Analyze(s, t);
  EXPECT_EQ(a.schedule_steps, steps);
  EXPECT_EQ(a.label_depth_steps, steps);
}

// ---------------------------------------------------------- 7.3 abstract chain

TEST(GsTest, AbstractChain6Smax2IsPrintedPhiGs) {
  const Target t = Named("abs6");
  const Synthesis s = Synth(t, Algorithm::kGs, 2);
  ExpectRules(s, Rules(0, {"0 0 -> 1-2", "0 0 -> 3-4", "0 0 -> 5-6", "4 5 -> 7-8", "2 3 -> 9-10"}, {}, {}));
  ExpectSteps(s, t, 2);
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{1, 9, 10, 7, 8, 6}));
}

TEST(GsTest, AbstractChain6Smax3) {
  const Target t = Named("abs6");
  const Synthesis s = Synth(t, Algorithm::kGs, 3);
  ExpectRules(s, Rules(0, {"0 0 -> 1-2", "0 2 -> 4-3", "0 0 -> 5-6", "0 6 -> 8-7", "4 5 -> 9-10"}, {}, {}));
  ExpectSteps(s, t, 3);
}

TEST(LinchpinTest, AbstractChain6IsPrintedPhiLinchpin) {
  const Target t = Named("abs6");
  const Synthesis s = Synth(t, Algorithm::kLinchpin);
  ExpectRules(s, Rules(0, {"0 0 -> 1-2", "0 0 -> 3-4", "0 2 -> 5-6", "0 4 -> 7-8", "5 7 -> 9-10"}, {},
                       {"1-2 -> 0 0", "3-4 -> 0 0", "5-6 -> 0 2", "7-8 -> 0 4"}));
  ExpectSteps(s, t, 3);
}

TEST(SingletonTest, AbstractChain6) {
  const Target t = Named("abs6");
  const Synthesis s = Synth(t, Algorithm::kSingleton);
  ExpectRules(s, Rules(0, {"0 0 -> 1-2", "0 2 -> 4-3", "0 4 -> 6-5", "0 6 -> 8-7", "0 8 -> 10-9"}, {},
                       {"1-2 -> 0 0", "3-4 -> 2 0", "5-6 -> 4 0", "7-8 -> 6 0"}));
  ExpectSteps(s, t, 5);
}

// --------------------------------------------------------- 7.4 abstract RGS

TEST(RgsTest, AbstractChain6Smax2IsPrintedPhiRgs) {
  const Target t = Named("abs6");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(0, {"0 0 -> 1-2", "1 2 -> 4-3", "1 8 -> 10-9"},
                       {"1-3 -> 6-5", "2-4 -> 8-7", "7-9 -> 12-11", "2-10 -> 14-13"},
                       {"1-2 -> 0 0", "5-7 -> 3 4", "3-6 -> 2-1", "4-8 -> 1-2"}));
  ExpectSteps(s, t, 3);
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{6, 5, 12, 11, 13, 14}));
}

TEST(RgsTest, AbstractChain6Smax3) {
  const Target t = Named("abs6");
  const Synthesis s = Synth(t, Algorithm::kRgs, 3);
  ExpectRules(s, Rules(0, {"0 0 -> 1-2", "0 2 -> 4-3", "4 6 -> 7-8"},
                       {"1-3 -> 6-5", "5-7 -> 10-9", "6-10 -> 12-11", "5-8 -> 14-13", "4-14 -> 16-15"},
                       {"1-2 -> 0 0", "4-5 -> 0 3", "3-6 -> 2-1"}));
  ExpectSteps(s, t, 3);
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{12, 11, 9, 13, 15, 16}));
}

TEST(RgsTest, AbstractChain4Smax2) {
  const Target t = Named("abs4");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(0, {"0 0 -> 1-2", "1 2 -> 4-3"}, {"1-3 -> 6-5", "2-4 -> 8-7"}, {"1-2 -> 0 0"}));
  ExpectSteps(s, t, 2);
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{6, 5, 7, 8}));
}

TEST(RgsTest, AbstractChain10Smax2) {
  const Target t = Named("abs10");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(0, {"0 0 -> 1-2", "1 2 -> 4-3", "1 2 -> 10-9", "1 8 -> 16-15", "12 20 -> 22-21"},
                       {"1-3 -> 6-5", "2-4 -> 8-7", "1-9 -> 12-11", "2-10 -> 14-13", "7-15 -> 18-17",
                        "2-16 -> 20-19", "19-21 -> 24-23", "11-22 -> 26-25"},
                       {"1-2 -> 0 0", "5-7 -> 3 4", "3-6 -> 2-1", "4-8 -> 1-2", "11-13 -> 9 10",
                        "9-12 -> 2-1", "10-14 -> 1-2", "17-19 -> 15 16", "15-18 -> 8-7", "16-20 -> 1-2"}));
  ExpectSteps(s, t, 4);
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{6, 5, 18, 17, 24, 23, 25, 26, 13, 14}));
}

TEST(RgsTest, SmaxOneIsIsomorphicToLinchpin) {
  for (const char* name : {"abs6", "chain6", "cross6", "tripod7"}) {
    const Target t = Named(name);
    EXPECT_TRUE(Isomorphic(Synth(t, Algorithm::kRgs, 1).ruleset, Synth(t, Algorithm::kLinchpin).ruleset))
        << name << "\nrgs:\n"
        << ToPaperString(Synth(t, Algorithm::kRgs, 1).ruleset) << "linchpin:\n"
        << ToPaperString(Synth(t, Algorithm::kLinchpin).ruleset);
  }
}

// ------------------------------------------------------ 4.1-4.3 the Lily targets

TEST(LilyTest, ChainRgsIsPhiMinus) {
  const Target t = Named("chain6");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(1,3) (2,3) -> (4,1)-(3,1)", "(1,3) (8,3) -> (10,1)-(9,1)"},
                       {"(1,1)-(3,3) -> (6,1)-(5,1)", "(2,1)-(4,3) -> (8,1)-(7,1)", "(7,1)-(9,3) -> (12,1)-(11,1)",
                        "(2,1)-(10,3) -> (14,1)-(13,1)"},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(5,3)-(7,3) -> (3,1) (4,1)", "(3,3)-(6,1) -> (2,1)-(1,1)",
                        "(4,3)-(8,1) -> (1,1)-(2,1)"}));
  ExpectSteps(s, t, 3);
  EXPECT_EQ(s.final_labels, (std::vector<Label>{{6, 1}, {5, 3}, {12, 1}, {11, 3}, {13, 1}, {14, 3}}));
}

TEST(LilyTest, CrossRgsIsPhiPlusCanonical) {
  const Target t = Named("cross6");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,4) -> (4,1)-(3,1)", "(0,0) (5,2) -> (8,1)-(7,1)",
                           "(1,3) (7,2) -> (10,1)-(9,1)"},
                       {"(1,1)-(3,2) -> (6,1)-(5,1)", "(2,1)-(10,3) -> (12,1)-(11,1)"},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(4,1)-(5,4) -> (0,0) (3,1)", "(3,2)-(6,1) -> (2,1)-(1,1)",
                        "(7,1)-(8,1) -> (5,2) (0,0)"}));
  ExpectSteps(s, t, 4);
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{6, 4, 9, 8, 11, 12}));
}

TEST(LilyTest, CrossRgsFlippedIsPhiPlusAsPrinted) {
  const Target t = Named("cross6");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2, {4});
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,4) -> (4,1)-(3,1)", "(0,0) (5,2) -> (8,1)-(7,1)",
                           "(2,3) (7,2) -> (10,1)-(9,1)"},
                       {"(1,1)-(3,2) -> (6,1)-(5,1)", "(1,1)-(10,3) -> (12,1)-(11,1)"},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(4,1)-(5,4) -> (0,0) (3,1)", "(3,2)-(6,1) -> (2,1)-(1,1)",
                        "(7,1)-(8,1) -> (5,2) (0,0)"}));
}

TEST(LilyTest, GsBaselines) {
  ExpectRules(Synth(Named("chain6"), Algorithm::kGs, 2),
              Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (0,0) -> (3,1)-(4,1)", "(0,0) (0,0) -> (5,1)-(6,1)",
                        "(4,3) (5,3) -> (7,1)-(8,1)", "(2,3) (3,3) -> (9,1)-(10,1)"}, {}, {}));
  const Target cross = Named("cross6");
  const Synthesis s = Synth(cross, Algorithm::kGs, 2);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,4) -> (4,1)-(3,1)", "(0,0) (3,3) -> (6,1)-(5,1)",
                           "(0,0) (0,0) -> (7,1)-(8,1)", "(5,2) (7,3) -> (9,1)-(10,1)"}, {}, {}));
  ExpectSteps(s, cross, 4);
}

TEST(LilyTest, ExtendedLinchpinChain) {
  const Target t = Named("chain6");
  const Synthesis s = Synth(t, Algorithm::kLinchpin);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (0,0) -> (3,1)-(4,1)", "(0,0) (2,3) -> (5,1)-(6,1)",
                           "(0,0) (4,3) -> (7,1)-(8,1)", "(5,3) (7,3) -> (9,1)-(10,1)"}, {},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(3,1)-(4,1) -> (0,0) (0,0)", "(5,1)-(6,1) -> (0,0) (2,3)",
                        "(7,1)-(8,1) -> (0,0) (4,3)"}));
  ExpectSteps(s, t, 3);
}

TEST(LilyTest, ExtendedLinchpinCross) {
  const Target t = Named("cross6");
  const Synthesis s = Synth(t, Algorithm::kLinchpin);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (0,0) -> (3,1)-(4,1)", "(0,0) (2,4) -> (5,1)-(6,1)",
                           "(0,0) (6,3) -> (7,1)-(8,1)", "(4,3) (8,2) -> (9,1)-(10,1)"}, {},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(3,1)-(4,1) -> (0,0) (0,0)", "(5,1)-(6,1) -> (0,0) (2,4)",
                        "(7,1)-(8,1) -> (0,0) (6,3)"}));
  ExpectSteps(s, t, 4);
}

TEST(LilyTest, SingletonBaselines) {
  const Target chain = Named("chain6");
  const Synthesis sc = Synth(chain, Algorithm::kSingleton);
  ExpectRules(sc, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,3) -> (4,1)-(3,1)", "(0,0) (4,3) -> (6,1)-(5,1)",
                            "(0,0) (6,3) -> (8,1)-(7,1)", "(0,0) (8,3) -> (10,1)-(9,1)"}, {},
                        {"(1,1)-(2,1) -> (0,0) (0,0)", "(3,1)-(4,1) -> (2,3) (0,0)", "(5,1)-(6,1) -> (4,3) (0,0)",
                         "(7,1)-(8,1) -> (6,3) (0,0)"}));
  ExpectSteps(sc, chain, 5);
  const Synthesis sx = Synth(Named("cross6"), Algorithm::kSingleton);
  const Ruleset links = Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,4) -> (4,1)-(3,1)", "(0,0) (3,3) -> (6,1)-(5,1)",
                                  "(0,0) (5,2) -> (8,1)-(7,1)", "(0,0) (8,3) -> (10,1)-(9,1)"}, {}, {});
  std::vector<Rule> got;
  for (const Rule& r : sx.ruleset.rules()) {
    if (r.kind == RuleKind::kLink) got.push_back(r);
  }
  EXPECT_TRUE(Equal(Ruleset(4, got), links)) << ToPaperString(sx.ruleset);
}

// ------------------------------------------------------- 7.6 extra lattice targets

TEST(RgsLatticeTest, Chain4) {
  const Target t = Named("chain4");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(1,3) (2,3) -> (4,1)-(3,1)"},
                       {"(1,1)-(3,3) -> (6,1)-(5,1)", "(2,1)-(4,3) -> (8,1)-(7,1)"}, {"(1,1)-(2,1) -> (0,0) (0,0)"}));
  EXPECT_EQ(s.final_labels, (std::vector<Label>{{6, 1}, {5, 3}, {7, 1}, {8, 3}}));
  ExpectSteps(s, t, 2);
}

TEST(RgsLatticeTest, L4) {
  const Target t = Named("L4");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(1,4) (2,3) -> (4,1)-(3,1)"},
                       {"(1,1)-(3,3) -> (6,1)-(5,1)", "(2,1)-(4,2) -> (8,1)-(7,1)"}, {"(1,1)-(2,1) -> (0,0) (0,0)"}));
  EXPECT_EQ(s.final_labels, (std::vector<Label>{{6, 4}, {5, 2}, {7, 1}, {8, 3}}));
  ExpectSteps(s, t, 2);
}

TEST(RgsLatticeTest, L5) {
  const Target t = Named("L5");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,3) -> (4,1)-(3,1)", "(2,3) (6,4) -> (7,1)-(8,1)"},
                       {"(1,1)-(3,3) -> (6,1)-(5,1)", "(1,1)-(7,3) -> (10,1)-(9,1)", "(5,1)-(8,2) -> (12,1)-(11,1)"},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(4,1)-(5,3) -> (0,0) (3,1)", "(3,3)-(6,1) -> (2,1)-(1,1)"}));
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{10, 9, 11, 12, 4}));
  ExpectSteps(s, t, 3);
}

TEST(RgsLatticeTest, Tripod7) {
  const Target t = Named("tripod7");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,3) -> (4,1)-(3,1)", "(2,3) (6,3) -> (7,1)-(8,1)",
                           "(1,3) (11,2) -> (14,1)-(13,1)"},
                       {"(1,1)-(3,3) -> (6,1)-(5,1)", "(1,1)-(7,3) -> (10,1)-(9,1)", "(5,1)-(8,3) -> (12,1)-(11,1)",
                        "(2,1)-(14,3) -> (16,1)-(15,1)"},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(4,1)-(5,3) -> (0,0) (3,1)", "(3,3)-(6,1) -> (2,1)-(1,1)",
                        "(9,3)-(11,3) -> (7,1) (8,1)", "(7,3)-(10,1) -> (2,1)-(1,1)", "(8,3)-(12,1) -> (6,1)-(5,1)"}));
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{10, 9, 13, 12, 4, 15, 16}));
  ExpectSteps(s, t, 4);
}

TEST(RgsLatticeTest, Chain10) {
  const Target t = Named("chain10");
  const Synthesis s = Synth(t, Algorithm::kRgs, 2);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(1,3) (2,3) -> (4,1)-(3,1)", "(1,3) (2,3) -> (10,1)-(9,1)",
                           "(1,3) (8,3) -> (16,1)-(15,1)", "(12,3) (20,3) -> (22,1)-(21,1)"},
                       {"(1,1)-(3,3) -> (6,1)-(5,1)", "(2,1)-(4,3) -> (8,1)-(7,1)", "(1,1)-(9,3) -> (12,1)-(11,1)",
                        "(2,1)-(10,3) -> (14,1)-(13,1)", "(7,1)-(15,3) -> (18,1)-(17,1)", "(2,1)-(16,3) -> (20,1)-(19,1)",
                        "(19,1)-(21,3) -> (24,1)-(23,1)", "(11,1)-(22,3) -> (26,1)-(25,1)"},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(5,3)-(7,3) -> (3,1) (4,1)", "(3,3)-(6,1) -> (2,1)-(1,1)",
                        "(4,3)-(8,1) -> (1,1)-(2,1)", "(11,3)-(13,3) -> (9,1) (10,1)", "(9,3)-(12,1) -> (2,1)-(1,1)",
                        "(10,3)-(14,1) -> (1,1)-(2,1)", "(17,3)-(19,3) -> (15,1) (16,1)", "(15,3)-(18,1) -> (8,1)-(7,1)",
                        "(16,3)-(20,1) -> (1,1)-(2,1)"}));
  ExpectSteps(s, t, 4);
}

TEST(RgsLatticeTest, Chain6Smax3) {
  const Target t = Named("chain6");
  const Synthesis s = Synth(t, Algorithm::kRgs, 3);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,3) -> (4,1)-(3,1)", "(4,3) (6,3) -> (7,1)-(8,1)"},
                       {"(1,1)-(3,3) -> (6,1)-(5,1)", "(5,3)-(7,3) -> (10,1)-(9,1)", "(6,1)-(10,3) -> (12,1)-(11,1)",
                        "(5,1)-(8,3) -> (14,1)-(13,1)", "(4,1)-(14,3) -> (16,1)-(15,1)"},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(4,1)-(5,3) -> (0,0) (3,1)", "(3,3)-(6,1) -> (2,1)-(1,1)"}));
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{12, 11, 9, 13, 15, 16}));
  ExpectSteps(s, t, 3);
}

TEST(RgsLatticeTest, Cross6Smax3) {
  const Target t = Named("cross6");
  const Synthesis s = Synth(t, Algorithm::kRgs, 3);
  ExpectRules(s, Rules(4, {"(0,0) (0,0) -> (1,1)-(2,1)", "(0,0) (2,4) -> (4,1)-(3,1)", "(0,0) (5,2) -> (8,1)-(7,1)",
                           "(1,3) (11,4) -> (14,1)-(13,1)"},
                       {"(1,1)-(3,2) -> (6,1)-(5,1)", "(6,1)-(7,4) -> (10,1)-(9,1)", "(4,1)-(9,4) -> (12,1)-(11,1)",
                        "(2,1)-(14,3) -> (16,1)-(15,1)"},
                       {"(1,1)-(2,1) -> (0,0) (0,0)", "(4,1)-(5,4) -> (0,0) (3,1)", "(3,2)-(6,1) -> (2,1)-(1,1)",
                        "(8,1)-(11,3) -> (0,0) (7,1)", "(7,3)-(12,1) -> (17,1)-(4,1)", "(10,1)-(17,2) -> (6,1)-(5,1)"}));
  EXPECT_EQ(FinalA(s), (std::vector<uint32_t>{10, 12, 13, 8, 15, 16}));
  ExpectSteps(s, t, 4);
}

TEST(RgsLatticeTest, Chain6Smax6IsOneBlock) {
  const Target t = Named("chain6");
  const Synthesis s = Synth(t, Algorithm::kRgs, 6);
  const RuleCounts c = CountRules(s.ruleset);
  EXPECT_EQ(c, (RuleCounts{5, 10, 4, 6}));
  ExpectSteps(s, t, 5);
  // The last grow rule has no reverse; markers 31, 32, 33 appear.
  bool last_grow = false;
  std::set<uint32_t> labels;
  for (const Rule& rule : s.ruleset.rules()) {
    const Rule r = Canonical(rule);
    if (r.kind == RuleKind::kLink && r.lhs[0] == RelLabel{0, 0} && r.lhs[1] == RelLabel{14, 3}) {
      last_grow = r.rhs[0] == RelLabel{22, 1} && r.rhs[1] == RelLabel{21, 1};
    }
    for (const RelLabel& l : {r.lhs[0], r.lhs[1], r.rhs[0], r.rhs[1]}) labels.insert(l.a);
  }
  EXPECT_TRUE(last_grow) << ToPaperString(s.ruleset);
  EXPECT_TRUE(labels.count(31) && labels.count(32) && labels.count(33)) << ToPaperString(s.ruleset);
  EXPECT_FALSE(labels.count(34));
}

}  // namespace
}  // namespace flotilla::synth
