// `flotilla run` on bad input, and the run plan the processes read. (The
// swarm itself runs in tests/swarm.)
#include <gtest/gtest.h>

#include <google/protobuf/text_format.h>

#include <filesystem>
#include <set>

#include "deploy/launch/host_limits.h"
#include "deploy/io/run_plan.h"
#include "tests/deploy/flotilla_process.h"

namespace {

using namespace flotilla::testing;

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
  EXPECT_NE(r.err.find("--rtf: swarm.real_time_factor must be a positive number, not 0"), std::string::npos) << r.err;
  r = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --robots-per-process 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--robots-per-process: must be >= 1"), std::string::npos) << r.err;
  r = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --discovery mesh");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--discovery: unknown discovery \"mesh\" (auto, all or hub)"), std::string::npos) << r.err;
  r = Flotilla("run " + Source("deploy/scenarios/swarm_chain.textproto") + " --discovery-timeout -1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--discovery-timeout: swarm.discovery_timeout_s must be a positive number, not -1"),
            std::string::npos)
      << r.err;
  r = Flotilla("run " + TempDir() + "/no_such.textproto");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no_such.textproto"), std::string::npos) << r.err;
  const std::string protocol = Write("bad_protocol.textproto", "target_file: \"" + kChain +
                                                                   "\"\nmodules: 12\nagents { protocol: \"lockd\" }\n");
  r = Flotilla("run " + protocol);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(protocol + ":3:1: unknown protocol \"lockd\" (plain or locked)"), std::string::npos) << r.err;
  r = Flotilla("sim " + Source("deploy/scenarios/delay_chain.textproto") + " --protocol safe");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--protocol: unknown protocol \"safe\" (plain or locked)"), std::string::npos) << r.err;
}

// What a new user tried: each is refused before anything starts, with the
// place and the cure, and nothing is left on disk.
TEST(RunCliTest, NonsenseIsRefusedBeforeAnythingStarts) {
  const std::string never = TempDir() + "/never_run";
  const std::string chain = Source("deploy/scenarios/swarm_chain.textproto");
  const std::string rtf = Write("negative_rtf.textproto", "target_file: \"" + kChain +
                                                              "\"\nmodules: 12\nswarm {\n  real_time_factor: -4\n}\n");
  Result r = Flotilla("run " + rtf + " --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(rtf + ":3:1: swarm.real_time_factor must be a positive number, not -4"), std::string::npos)
      << r.err;
  const std::string retry = Write("negative_retry.textproto", "target_file: \"" + kChain +
                                                                  "\"\nmodules: 12\nagents { retry_s: -1 }\n");
  r = Flotilla("run " + retry + " --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(retry + ":3:1: agents.retry_s must be a positive number, not -1"), std::string::npos) << r.err;
  r = Flotilla("run " + chain + " --wall-limit -5 --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--wall-limit"), std::string::npos) << r.err;
  r = Flotilla("run " + chain + " --modules 3 --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--modules: 3 modules cannot build the 6-module target"), std::string::npos) << r.err;
  // A hexagonal target in the square-module tank.
  const std::string hex = Write("hex_tank.textproto", "target { name: \"hex3\" connectors: 6 module { x: 0 y: 0 } "
                                                      "module { x: 1 y: 0 } module { x: 2 y: 0 } "
                                                      "bond { a: 0 b: 1 } bond { a: 1 b: 2 } }\n"
                                                      "modules: 6\nworld: \"tank\"\n");
  r = Flotilla("run " + hex + " --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(hex + ":3:1: the tank's Lily modules are square (N = 4): a target of modules with N = 6"),
            std::string::npos) << r.err;
  // More processes than the host can hold: refused before one is spawned.
  r = Flotilla("run " + chain + " --modules 100000 --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("100002 processes need about"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--robots-per-process"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(never));
}

// A study as a Slurm job array: what it cannot do is refused before any
// folder is made.
TEST(RunCliTest, ASlurmStudyIsRefusedWhatItCannotDo) {
  const std::string never = TempDir() + "/never_submitted";
  const std::string chain = Source("deploy/scenarios/swarm_chain.textproto") + " --virtual-time";
  Result r = Flotilla("run " + chain + " --slurm --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--slurm runs a study (--runs N, --sweep KEY=...)"), std::string::npos) << r.err;
  r = Flotilla("run " + chain + " --runs 2 --sbatch=--time=5 --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("is for --slurm"), std::string::npos) << r.err;
  r = Flotilla("run " + chain + " --runs 2 --slurm --sbatch=partition=short --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("expected one sbatch option, such as --sbatch=--partition=short"), std::string::npos) << r.err;
  r = Flotilla("run " + chain + " --runs 2 --slurm --domain 59 --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--slurm: the runs of a job array cannot share a fixed DDS domain"), std::string::npos)
      << r.err;
  // No Slurm here (its commands not on PATH).
  const std::string cmd = "PATH=/nonexistent " + std::string(FLOTILLA_BIN) + " run " + chain +
                          " --runs 2 --slurm --out " + never + " 2>" + TempDir() + "/err";
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string err = Slurp(TempDir() + "/err");
  EXPECT_NE(err.find("--slurm: no sbatch on PATH"), std::string::npos) << err;
  EXPECT_NE(err.find("run the study from a Slurm cluster's login node"), std::string::npos) << err;
  // One swarm over an allocation's nodes, outside any allocation.
  r = Flotilla("run " + chain + " --hosts slurm --out " + never);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--hosts slurm: not inside a Slurm allocation"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(never));
}

// A hand-edited ruleset: two rules with one left side are refused at their
// line; one that a small swarm finds deadlocking is said before the run.
TEST(RunCliTest, ARulesetFromAFileIsCheckedBeforeItRuns) {
  const std::string dup = Write("dup.textproto", R"(name: "dup"
connectors: 4
target { connectors: 4 module { x: 0 y: 0 } module { x: 1 y: 0 } bond { a: 0 b: 1 } }
rule { kind: LINK l1 {} l2 {} r1 { a: 1 h: 1 } r2 { a: 2 h: 1 } }
rule { kind: LINK l1 {} l2 {} r1 { a: 3 h: 1 } r2 { a: 4 h: 1 } }
)");
  Result r = Flotilla("sim --ruleset " + dup + " --runs 1 --steps 100");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(dup + ":5:1: rule 1 has the left side of rule 0"), std::string::npos) << r.err;
  // A chain of 3 with only the first link: the third module never joins.
  const std::string dead = Write("dead.textproto", R"(name: "dead"
connectors: 4
target { connectors: 4 module { x: 0 y: 0 } module { x: 1 y: 0 } module { x: 2 y: 0 } bond { a: 0 b: 1 } bond { a: 1 b: 2 } }
rule { kind: LINK l1 {} l2 {} r1 { a: 1 h: 1 } r2 { a: 2 h: 1 } }
)");
  r = Flotilla("sim --ruleset " + dead + " --runs 1 --steps 100");
  EXPECT_NE(r.err.find("flotilla sim: warning: " + dead + ": 3 modules can end where the target is out of reach"),
            std::string::npos) << r.err;
}

TEST(HostLimitsTest, ASwarmThatDoesNotFitNamesTheLimit) {
  flotilla::deploy::HostLimits h;
  EXPECT_TRUE(flotilla::deploy::CheckFitsHost(h, 1000000, 1000000).ok());  // nothing known: nothing refused
  h.tasks_free = 1200;
  h.tasks_limit = "kernel.pid_max";
  h.memory_free_bytes = 1ll << 30;
  h.memory_limit = "MemAvailable";
  EXPECT_TRUE(flotilla::deploy::CheckFitsHost(h, 26, 24).ok());
  flotilla::Status st = flotilla::deploy::CheckFitsHost(h, 102, 100);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("102 processes need about 1224 threads; this host has room for 1200 (kernel.pid_max)"),
            std::string::npos) << st.message();
  h.tasks_free = -1;
  st = flotilla::deploy::CheckFitsHost(h, 50, 100000);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("of memory; 1 GiB is free (MemAvailable)"), std::string::npos) << st.message();
  EXPECT_TRUE(flotilla::deploy::ReadHostLimits().tasks_free > 0);  // this machine says something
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
// Launchers started together (pids n and n+1, one second) drew one id when
// it was made of the clock and the pid: then each took the other's processes
// for its own.
TEST(RunPlanTest, RunIdsAreNeverZeroAndDoNotRepeat) {
  std::set<uint32_t> seen;
  for (int i = 0; i < 4096; ++i) {
    const uint32_t id = flotilla::deploy::NewRunId();
    EXPECT_NE(id, 0u);
    seen.insert(id);
  }
  // 4096 draws of 32 bits collide with probability about 0.002.
  EXPECT_GE(seen.size(), 4095u);
}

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

// The delay goes from the scenario to the agents typed: no digit is lost on
// the way, and a plan's delay is checked as a scenario's would be.
TEST(RunPlanTest, CarriesTheDelayExactly) {
  flotilla::deploy::SimOverrides ov;
  ov.link_delay = "normal:0.123456789012345,1e-9";
  auto setup = flotilla::deploy::LoadSimSetup(Source("deploy/scenarios/swarm_chain.textproto"), ov);
  ASSERT_TRUE(setup.ok()) << setup.status().message();
  const flotilla::pb::RunPlan plan = flotilla::deploy::MakeRunPlan(*setup, 5, 6, "/tmp/x");
  auto loaded = flotilla::deploy::ParseRunPlan(plan.SerializeAsString(), "plan.pb");
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded->link.delay.kind, flotilla::agent::DelaySpec::Kind::kNormal);
  EXPECT_EQ(loaded->link.delay.a, 0.123456789012345);
  EXPECT_EQ(loaded->link.delay.b, 1e-9);

  auto refused = [&](const std::string& edit, const std::string& field) {
    flotilla::pb::RunPlan p = plan;
    ASSERT_TRUE(google::protobuf::TextFormat::MergeFromString(edit, &p)) << edit;
    auto r = flotilla::deploy::ParseRunPlan(p.SerializeAsString(), "plan.pb");
    ASSERT_FALSE(r.ok()) << edit;
    EXPECT_NE(r.status().message().find(field), std::string::npos) << r.status().message();
  };
  refused("link { delay: \"0.1\" }", "link");
  refused("link_delay { kind: UNIFORM a: 0.3 b: 0.1 }", "high below low");
  refused("link_delay { kind: CONSTANT a: -1 }", "negative");
  refused("link_delay { kind: SAMPLES }", "no delay samples");
  refused("link_delay { kind: CONSTANT a: inf }", "finite");
}

}  // namespace
