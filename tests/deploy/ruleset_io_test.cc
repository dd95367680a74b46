#include "deploy/io/ruleset_io.h"

#include <gtest/gtest.h>

#include "tests/synth/test_targets.h"

namespace flotilla::deploy {
namespace {

StatusOr<RulesetFile> RulesetFromText(const std::string& text) {
  Parsed<pb::Ruleset> p;
  p.path = "r.textproto";
  p.tree = std::make_unique<google::protobuf::TextFormat::ParseInfoTree>();
  if (Status s = ParseTextproto(p.path, text, &p.message, p.tree.get()); !s.ok()) return s;
  return RulesetFromProto(p.message, p.map());
}

const char* kTarget = "target { connectors: 4 module { x: 0 y: 0 } module { x: 1 y: 0 } bond { a: 0 b: 1 } }\n";

TEST(RulesetIoTest, RoundTripOfASynthesizedRuleset) {
  const synth::Target t = synth::testing::Named("cross6");
  synth::SynthOptions o;
  auto s = synth::Synthesize(t, o);
  ASSERT_TRUE(s.ok());
  std::string text;
  ASSERT_TRUE(google::protobuf::TextFormat::PrintToString(RulesetToProto(*s, t), &text));
  auto back = RulesetFromText(text);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_TRUE(synth::Equal(back->ruleset, s->ruleset));
  EXPECT_EQ(back->algorithm, "rgs");
  EXPECT_EQ(back->smax, 2);
  EXPECT_EQ(back->target.size(), 6);
}

TEST(RulesetIoTest, LabelNeverProduced) {
  auto r = RulesetFromText(std::string("connectors: 4\n") + kTarget +
                    "rule { kind: LINK l1 { a: 0 h: 0 } l2 { a: 7 h: 3 } r1 { a: 1 h: 1 } r2 { a: 2 h: 1 } }\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("r.textproto:3:1: rule 0 reads label 7, which no rule ever produces"),
            std::string::npos)
      << r.status();
}

TEST(RulesetIoTest, HopOutsideRange) {
  auto r = RulesetFromText(std::string("connectors: 4\n") + kTarget +
                    "rule { kind: LINK l1 { a: 0 h: 0 } l2 { a: 0 h: 0 } r1 { a: 1 h: 5 } r2 { a: 2 h: 1 } }\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("r.textproto:3:1: rule 0: hop 5 is outside 0..4"), std::string::npos)
      << r.status();
}

TEST(RulesetIoTest, MissingKindAndTarget) {
  auto r = RulesetFromText(std::string("connectors: 4\n") + kTarget + "rule { l1 { a: 0 } }\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("'kind' must be"), std::string::npos);
  auto no_target = RulesetFromText("connectors: 4\n");
  ASSERT_FALSE(no_target.ok());
  EXPECT_NE(no_target.status().message().find("no 'target'"), std::string::npos);
}

TEST(RulesetIoTest, ConnectorsMustMatchTheTarget) {
  auto r = RulesetFromText(std::string("connectors: 6\n") + kTarget);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("r.textproto:1:1: the ruleset is for N = 6"), std::string::npos)
      << r.status();
}

TEST(RulesetIoTest, ErrorsInsideTheEmbeddedTargetHaveTheirPosition) {
  auto r = RulesetFromText("connectors: 4\ntarget {\n  connectors: 4\n  module { x: 0 y: 0 }\n  module { x: 0 y: 0 }\n}\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("r.textproto:5:3: module 1: two modules on one cell"), std::string::npos)
      << r.status();
}

}  // namespace
}  // namespace flotilla::deploy
