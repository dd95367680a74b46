// The `flotilla` command as a user runs it: a real process, its output and
// its exit code (0 done, 1 the run failed, 2 bad input or usage).
#include <gtest/gtest.h>

#include "tests/deploy/flotilla_process.h"

namespace {

using namespace flotilla::testing;

TEST(CliTest, SynthPrintsTheChainRulesetAndItsAnalysis) {
  const Result r = Flotilla("synth " + Source("deploy/targets/chain6.textproto") + " --algo rgs --smax 2");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("(7,1)-(9,3) -> (12,1)-(11,1)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("concurrent steps: 3 (schedule 3, label depth 3)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("maximum yield: 4 with 24 modules"), std::string::npos) << r.out;
}

TEST(CliTest, HelpOnEveryCommand) {
  EXPECT_EQ(Flotilla("--help").code, 0);
  const Result r = Flotilla("synth --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--smax"), std::string::npos);
}

TEST(CliTest, UsageErrorsExitTwo) {
  EXPECT_EQ(Flotilla("").code, 2);
  EXPECT_EQ(Flotilla("frobnicate").code, 2);
  EXPECT_EQ(Flotilla("synth").code, 2);
  EXPECT_EQ(Flotilla("synth " + Source("deploy/targets/chain6.textproto") + " --algo nope").code, 2);
  EXPECT_EQ(Flotilla("--log-level loud synth " + Source("deploy/targets/chain6.textproto")).code, 2);
  const Result smax = Flotilla("synth " + Source("deploy/targets/chain6.textproto") + " --smax 0");
  EXPECT_EQ(smax.code, 2);
  EXPECT_NE(smax.err.find("S_max"), std::string::npos);
}

TEST(CliTest, BadTargetExitsTwoWithFileLineAndWhat) {
  const std::string path =
      Write("cycle.textproto", "connectors: 4\nmodule { x: 0 y: 0 }\nmodule { x: 1 y: 0 }\nmodule { x: 1 y: 1 }\n"
                               "module { x: 0 y: 1 }\nbond { a: 0 b: 1 }\nbond { a: 1 b: 2 }\nbond { a: 2 b: 3 }\n"
                               "bond { a: 3 b: 0 }\n");
  const Result r = Flotilla("synth " + path);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(path + ":9:1: bond 3: bond 3-0 closes a cycle"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_EQ(Flotilla("synth /nonexistent.textproto").code, 2);
}

TEST(CliTest, OutputFileRoundTripsThroughVerify) {
  const std::string out = TempDir() + "/cross.textproto";
  Result r = Flotilla("synth " + Source("deploy/targets/cross6.textproto") + " -o " + out + " --check");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("invariants I1-I7 hold"), std::string::npos);
  r = Flotilla("synth --ruleset " + out + " --verify --modules 12");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("maximum yield 2 is reachable from every reachable state"), std::string::npos) << r.out;
}

TEST(CliTest, VerifyReportsTheBrokenPrintedCrossRulesetAsDeadlocking) {
  const std::string out = TempDir() + "/cross_ok.textproto";
  ASSERT_EQ(Flotilla("synth " + Source("deploy/targets/cross6.textproto") + " -o " + out).code, 0);
  // The printed reverse rule (7,1)-(8,1) -> (5,3) (0,0) instead of (5,2) (spec 4.2).
  std::string text = Slurp(out);
  const std::string good = "r1 {\n    a: 5\n    h: 2\n  }";
  const size_t at = text.find(good);
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, good.size(), "r1 {\n    a: 5\n    h: 3\n  }");
  const std::string broken = Write("cross_broken.textproto", text);
  const Result r = Flotilla("synth --ruleset " + broken + " --verify --modules 12");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("DEADLOCK"), std::string::npos) << r.out;
}

// The asynchronous verifier finds plain RGS on the chain unsafe (exit 1, a
// trace) and the locked protocol's guarantee safe (exit 0); the protocol
// needs --async.
TEST(CliTest, VerifyAsyncUnderTheLockedProtocol) {
  const std::string chain = Source("deploy/targets/chain6.textproto");
  Result r = Flotilla("synth " + chain + " --verify --async --modules 12");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("shortest trace to a wrong structure"), std::string::npos) << r.out;
  r = Flotilla("synth " + chain + " --verify --async --protocol locked --modules 12");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("verify (asynchronous updates, locked protocol)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no shape the instant model never forms"), std::string::npos) << r.out;
  r = Flotilla("synth " + chain + " --verify --protocol locked");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--protocol locked goes with --verify --async"), std::string::npos) << r.err;
}

TEST(CliTest, JsonIsOneDocument) {
  const Result r = Flotilla("synth " + Source("deploy/targets/abs6.textproto") + " --format json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.front(), '{');
  EXPECT_NE(r.out.find("\"format\": \"flotilla.synth.v1\""), std::string::npos);
  EXPECT_NE(r.out.find("\"text\": \"7-9 -> 12-11\""), std::string::npos) << r.out;
}

TEST(CliTest, OutputIsNotLeftHalfWritten) {
  const Result r = Flotilla("synth " + Source("deploy/targets/chain6.textproto") + " -o /nonexistent-dir/x.textproto");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("/nonexistent-dir/x.textproto"), std::string::npos);
}

}  // namespace
