// `flotilla run` on bad input, and the run plan the processes read. (The
// swarm itself runs in tests/swarm.)
#include <gtest/gtest.h>

#include <google/protobuf/text_format.h>

#include <filesystem>

#include "deploy/run_plan.h"
#include "tests/deploy/flotilla_process.h"

namespace {

using namespace flotilla::testing;

const std::string kChain = Source("deploy/targets/chain6.textproto");

TEST(RunCliTest, BadSwarmValuesNameTheirPlace) {
  const std::string bad = Write("bad_swarm.textproto", "target_file: \"" + kChain +
                                                           "\"\nmodules: 12\nswarm {\n  domain_id: 400\n}\n");
  Result r = Flotilla("run " + bad + " --out " + TempDir() + "/never");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(bad + ":3:1: a DDS domain id lies in 0..232"), std::string::npos) << r.err;
  const std::string yield = Write("bad_yield.textproto", "target_file: \"" + kChain +
                                                             "\"\nmodules: 12\nstop { target_yield: 3 }\n");
  r = Flotilla("run " + yield);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(yield + ":3:1: target yield 3 is more than 12 modules allow (2)"), std::string::npos) << r.err;
  r = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --rtf 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--rtf: the real-time factor must be > 0"), std::string::npos) << r.err;
  r = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --robots-per-process 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--robots-per-process: must be >= 1"), std::string::npos) << r.err;
  r = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --discovery mesh");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--discovery: unknown discovery \"mesh\" (auto, all or hub)"), std::string::npos) << r.err;
  r = Flotilla("run " + TempDir() + "/no_such.textproto");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no_such.textproto"), std::string::npos) << r.err;
}

TEST(RunCliTest, AFolderThatHoldsARunIsNotOverwritten) {
  const std::string dir = TempDir() + "/used_run";
  std::filesystem::create_directories(dir);
  Write("used_run/summary.json", "{}\n");
  const Result r = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --out " + dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("already holds a run"), std::string::npos) << r.err;
  EXPECT_EQ(Slurp(dir + "/summary.json"), "{}\n");
}

// What flotilla run writes is what the processes read back.
TEST(RunPlanTest, RoundTripsThroughTheRunFolder) {
  flotilla::deploy::SimOverrides ov;
  ov.link_delay = "uniform:0.05,0.2";
  ov.loss = 0.1;
  ov.robots_per_process = 4;
  auto setup = flotilla::deploy::LoadSimSetup(Source("deploy/scenarios/swarm_cross.textproto"), ov);
  ASSERT_TRUE(setup.ok()) << setup.status().message();
  const flotilla::pb::RunPlan plan = flotilla::deploy::MakeRunPlan(*setup, 77, 123, "/tmp/x");
  std::string text;
  ASSERT_TRUE(google::protobuf::TextFormat::PrintToString(plan, &text));
  const std::string path = Write("plan.textproto", text);
  auto loaded = flotilla::deploy::LoadRunPlan(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded->proto.run_id(), 77u);
  EXPECT_EQ(loaded->proto.domain_id(), 123u);
  EXPECT_EQ(loaded->proto.modules(), 24u);
  EXPECT_EQ(loaded->hosts(), 6);
  EXPECT_EQ(loaded->ruleset.target.size(), 6);
  EXPECT_EQ(loaded->ruleset.ruleset.rules().size(), setup->rulesets.front().ruleset.rules().size());
  EXPECT_EQ(loaded->link.delay.kind, flotilla::agent::DelaySpec::Kind::kUniform);
  EXPECT_DOUBLE_EQ(loaded->link.delay.b, 0.2);
  EXPECT_DOUBLE_EQ(loaded->link.loss, 0.1);
  EXPECT_DOUBLE_EQ(loaded->controller.retry_s, setup->agent.controller.retry_s);
  EXPECT_GT(loaded->controller.unlink_rate_hz, 0);
  // A damaged plan names its place.
  const std::string bad = Write("bad_plan.textproto", "modules: 1\n");
  auto b = flotilla::deploy::LoadRunPlan(bad);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find(bad), std::string::npos) << b.status().message();
}

}  // namespace
