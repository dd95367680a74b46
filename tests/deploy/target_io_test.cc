// Loading targets from text format: every error names the file, line and
// column and says what is wrong.
#include "deploy/io/target_io.h"

#include <gtest/gtest.h>

#include <fstream>

#include "synth/shape_id.h"
#include "tests/synth/test_targets.h"

namespace flotilla::deploy {
namespace {

StatusOr<synth::Target> TargetFromText(const std::string& text) {
  Parsed<pb::Target> p;
  p.path = "t.textproto";
  p.tree = std::make_unique<google::protobuf::TextFormat::ParseInfoTree>();
  if (Status s = ParseTextproto(p.path, text, &p.message, p.tree.get()); !s.ok()) return s;
  return TargetFromProto(p.message, p.map());
}

void ExpectError(const std::string& text, const std::string& where, const std::string& what) {
  auto t = TargetFromText(text);
  ASSERT_FALSE(t.ok()) << "accepted:\n" << text;
  EXPECT_EQ(t.status().code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(t.status().message().rfind(where, 0), 0u) << t.status().message();
  EXPECT_NE(t.status().message().find(what), std::string::npos) << t.status().message();
}

const char* kChain3 = "connectors: 4\nmodule { x: 0 y: 0 }\nmodule { x: 1 y: 0 }\nmodule { x: 2 y: 0 }\n";

TEST(TargetIoTest, LoadsALatticeChainWithDerivedSlots) {
  auto t = TargetFromText(std::string(kChain3) + "bond { a: 0 b: 1 }\nbond { a: 1 b: 2 }\n");
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->size(), 3);
  EXPECT_EQ(t->edges()[0].slot_a, 1);
  EXPECT_EQ(t->edges()[0].slot_b, 3);
}

TEST(TargetIoTest, UnknownFieldIsRejectedWithItsPosition) {
  ExpectError("connectors: 4\nmodule { x: 0 y: 0 colour: 3 }\n", "t.textproto:2:", "no field named \"colour\"");
}

TEST(TargetIoTest, SyntaxErrorHasItsPosition) {
  ExpectError("connectors: 4\nmodule { x: 0 y: 0\n", "t.textproto:3:1", "");
}

TEST(TargetIoTest, Cycle) {
  ExpectError("connectors: 4\nmodule { x: 0 y: 0 }\nmodule { x: 1 y: 0 }\nmodule { x: 1 y: 1 }\nmodule { x: 0 y: 1 }\n"
              "bond { a: 0 b: 1 }\nbond { a: 1 b: 2 }\nbond { a: 2 b: 3 }\nbond { a: 3 b: 0 }\n",
              "t.textproto:9:1: bond 3", "closes a cycle");
}

TEST(TargetIoTest, Disconnected) {
  ExpectError(std::string(kChain3) + "bond { a: 0 b: 1 }\n", "t.textproto:4:1: module 2", "disconnected");
}

TEST(TargetIoTest, SlotUsedTwice) {
  ExpectError("connectors: 4\nmodule {}\nmodule {}\nmodule {}\n"
              "bond { a: 0 b: 1 slot_a: 1 slot_b: 3 }\nbond { a: 0 b: 2 slot_a: 1 slot_b: 3 }\n",
              "t.textproto:6:1: bond 1", "slot 1 of module 0 is used twice");
}

TEST(TargetIoTest, SlotOutsideRange) {
  ExpectError("connectors: 4\nmodule {}\nmodule {}\nbond { a: 0 b: 1 slot_a: 5 slot_b: 3 }\n",
              "t.textproto:4:1: bond 0", "slot 5 is outside 1..4");
}

TEST(TargetIoTest, TwoModulesOnOneCell) {
  ExpectError("connectors: 4\nmodule { x: 0 y: 0 }\nmodule { x: 0 y: 0 }\nbond { a: 0 b: 1 }\n",
              "t.textproto:3:1: module 1", "two modules on one cell");
}

TEST(TargetIoTest, ModulesOverlapWhenBondsAreLaidOut) {  // no cells: found from the slots
  ExpectError("connectors: 4\nmodule {}\nmodule {}\nmodule {}\nmodule {}\nmodule {}\n"
              "bond { a: 0 b: 1 slot_a: 1 slot_b: 3 }\nbond { a: 1 b: 2 slot_a: 2 slot_b: 4 }\n"
              "bond { a: 2 b: 3 slot_a: 3 slot_b: 1 }\nbond { a: 3 b: 4 slot_a: 4 slot_b: 2 }\n",
              "t.textproto:6:1: module 4", "two modules on one cell");
}

TEST(TargetIoTest, TooFewConnectors) {
  ExpectError("connectors: 1\nmodule {}\n", "t.textproto:1:1", "N must be >= 2");
}

TEST(TargetIoTest, MissingConnectors) { ExpectError("module {}\n", "t.textproto", "'connectors' (N >= 2) is required"); }

TEST(TargetIoTest, Empty) { ExpectError("connectors: 4\n", "t.textproto:1:1", "the target is empty"); }

TEST(TargetIoTest, NotNeighbouringCells) {
  ExpectError("connectors: 4\nmodule { x: 0 y: 0 }\nmodule { x: 2 y: 0 }\nbond { a: 0 b: 1 }\n",
              "t.textproto:4:1: bond 0", "not neighbouring cells");
}

TEST(TargetIoTest, BondToAMissingModule) {
  ExpectError("connectors: 4\nmodule { x: 0 y: 0 }\nbond { a: 0 b: 7 }\n", "t.textproto:3:1: bond 0",
              "module 7 does not exist");
}

TEST(TargetIoTest, HalfACell) {
  ExpectError("connectors: 4\nmodule { x: 0 }\n", "t.textproto:2:1: module 0", "needs both x and y");
}

TEST(TargetIoTest, AbstractTargetsHaveNoSlots) {
  ExpectError("abstract: true\nmodule {}\nmodule {}\nbond { a: 0 b: 1 slot_a: 1 slot_b: 1 }\n",
              "t.textproto:4:1: bond 0", "no slots");
  ExpectError("abstract: true\nconnectors: 4\nmodule {}\n", "t.textproto:2:1", "has no connectors");
}

TEST(TargetIoTest, MissingFileIsNotFound) {
  auto t = LoadTarget("/nonexistent/target.textproto");
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.status().code(), Status::Code::kNotFound);
}

// A device or a folder is not a file to read: /dev/zero would never end.
TEST(TargetIoTest, OnlyRegularFilesAreRead) {
  for (const char* path : {"/dev/zero", "/tmp"}) {
    auto t = LoadTarget(path);
    ASSERT_FALSE(t.ok()) << path;
    EXPECT_EQ(t.status().code(), Status::Code::kInvalidArgument) << path;
    EXPECT_NE(t.status().message().find("not a regular file"), std::string::npos) << t.status().message();
  }
}

// The files shipped in deploy/targets are the targets of spec 7.1.
TEST(ShippedTargetsTest, MatchTheSpecification) {
  const std::string dir = std::string(FLOTILLA_SOURCE_DIR) + "/deploy/targets/";
  for (const char* name : {"chain4", "chain6", "chain10", "cross6", "L4", "L5", "tripod7", "plus9", "abs4", "abs6",
                           "abs10"}) {
    auto t = LoadTarget(dir + name + ".textproto");
    ASSERT_TRUE(t.ok()) << t.status();
    const synth::Target expected = synth::testing::Named(name);
    EXPECT_EQ(t->name(), name);
    EXPECT_EQ(t->size(), expected.size());
    EXPECT_EQ(t->connectors(), expected.connectors());
    ASSERT_EQ(t->edges().size(), expected.edges().size()) << name;
    for (size_t e = 0; e < expected.edges().size(); ++e) {
      EXPECT_EQ(t->edges()[e].a, expected.edges()[e].a);
      EXPECT_EQ(t->edges()[e].b, expected.edges()[e].b);
      EXPECT_EQ(t->edges()[e].slot_a, expected.edges()[e].slot_a);
      EXPECT_EQ(t->edges()[e].slot_b, expected.edges()[e].slot_b);
    }
    EXPECT_EQ(synth::ShapeIdOf(t->AsStructure()), synth::ShapeIdOf(expected.AsStructure())) << name;
  }
}

TEST(TargetIoTest, RoundTripThroughTheMessage) {
  const synth::Target cross = synth::testing::Named("cross6");
  const pb::Target msg = TargetToProto(cross);
  std::string text;
  ASSERT_TRUE(google::protobuf::TextFormat::PrintToString(msg, &text));
  auto back = TargetFromText(text);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(synth::ShapeIdOf(back->AsStructure()), synth::ShapeIdOf(cross.AsStructure()));
}

}  // namespace
}  // namespace flotilla::deploy
