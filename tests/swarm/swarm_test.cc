// The swarm of processes, end to end: `flotilla run` starts a real
// flotilla-world and one flotilla-agent per robot on a real Cyclone DDS
// domain (loopback, each test its own domain id: tests/README.md). The
// scenarios run at 1000x real time; bus latency is then a few hundred
// microseconds of wall time, a fraction of a simulated second.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "deploy/launch/process_group.h"
#include "idl/bus.h"
#include "tests/swarm/real_time_faults.h"
#include "tests/swarm/swarm_harness.h"

namespace flotilla {
namespace {

namespace fs = std::filesystem;

using namespace swarm_testing;

// The locked protocol (agent/PROTOCOL.md): at 1000x a millisecond of bus
// latency is a simulated second, enough for plain RGS to fire now and then
// on a label an update has not reached yet (docs/propagation.md),
// and a wrong structure traps 24 robots short of the target until the time
// limit (seen once in a CI run: one stale firing, yield 2 of 4 at 200,000 s).
const std::vector<std::string> kLocked = {"--protocol", "locked"};

// `yield`: the target yield the run stops at (0: the maximum, 4, every
// robot in a chain; its time has a long tail: 9,600 s simulated on average,
// 19,000 s at the 90th percentile, against about 1,000 s to yield 2).
void ExpectAssembles(const std::string& scenario, const std::string& tag, int domain, int robots_per_process,
                     int yield = 0) {
  const fs::path dir = FreshDir(tag);
  std::vector<std::string> extra = {"--robots-per-process", std::to_string(robots_per_process)};
  extra.insert(extra.end(), kLocked.begin(), kLocked.end());
  if (yield > 0) extra.insert(extra.end(), {"--target-yield", std::to_string(yield)});
  const int expected = yield > 0 ? yield : 4;
  const Outcome o = Run(scenario, dir, domain, extra);
  ASSERT_EQ(o.code, 0) << o.output;
  const nlohmann::json w = ReadJson(dir / "world.json");
  EXPECT_EQ(w["end"], "target_yield");
  EXPECT_EQ(w["final_yield"], expected);
  EXPECT_EQ(w["faults"]["wrong_structures"], 0);
  EXPECT_GT(w["applications"].get<int>(), 5 * expected);
  const nlohmann::json s = ReadJson(dir / "summary.json");
  EXPECT_EQ(s["exit_code"], 0);
  EXPECT_EQ(s["protocol"], "locked");
  EXPECT_EQ(w["faults"]["stale_firings"], 0);
  EXPECT_EQ(s["agent_processes"], (24 + robots_per_process - 1) / robots_per_process);
  EXPECT_TRUE(s["ended_early"].empty()) << s["ended_early"].dump();
  EXPECT_GT(s["link"]["messages"]["delivered"].get<int>(), 100);
  for (int h = 0; h < s["agent_processes"].get<int>(); ++h) {
    EXPECT_TRUE(fs::exists(dir / ("agent-" + std::to_string(h) + ".log"))) << h;
  }
  // The history the swarm wrote is a valid sequence of grammar steps. At
  // 1000x a millisecond of scheduling delay on a loaded 2-core machine is a
  // simulated second, so the bound on disagreeing ends is 120 simulated
  // seconds: 120 ms of wall time.
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  EXPECT_NE(check.output.find("every one a valid step"), std::string::npos) << check.output;
  ExpectNoneLeft(dir);
  Done(dir);
}

TEST(SwarmTest, TwentyFourProcessesAssembleTheChain) {
  ExpectAssembles("deploy/scenarios/swarm_chain.textproto", "chain", 32, 1);
}

// The cross and scaling mode to two of the four assemblies: the chain above
// takes every robot into one, and the long tail of the last (unlinks taking
// wrong pieces apart) says nothing new about another target or another
// placement of robots in processes.
TEST(SwarmTest, TwentyFourProcessesAssembleTheCross) {
  ExpectAssembles("deploy/scenarios/swarm_cross.textproto", "cross", 33, 1, 2);
}

// Scaling mode: six robots per process, each still its own robot on the bus.
TEST(SwarmTest, ScalingModeHostsSeveralRobotsPerProcess) {
  ExpectAssembles("deploy/scenarios/swarm_chain.textproto", "scaling", 34, 6, 2);
}

// Hub discovery (the default above 32 processes; forced here on 24): only
// the world is a discovery peer, every link message goes through its relay,
// and the swarm still builds chains (two of four: locked, as above), with a
// valid history.
TEST(SwarmTest, HubDiscoveryRelaysEveryLinkAndAssembles) {
  const fs::path dir = FreshDir("hub");
  const Outcome o =
      flotilla::Run("deploy/scenarios/swarm_chain.textproto", dir, 41,
                    {"--discovery", "hub", "--protocol", "locked", "--target-yield", "2"});
  ASSERT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("hub discovery"), std::string::npos) << o.output;
  const nlohmann::json w = ReadJson(dir / "world.json");
  EXPECT_EQ(w["final_yield"], 2);
  EXPECT_GT(w["relayed"].get<int>(), 100);
  const nlohmann::json s = ReadJson(dir / "summary.json");
  EXPECT_EQ(s["discovery"], "hub");
  // Whether the hops were late is the machine's (this one may be busy): the
  // summary says it, consistently.
  const nlohmann::json& late = s["link"]["late_hops"];
  EXPECT_GT(late["measured"].get<int>(), 100) << s["link"].dump();
  EXPECT_LE(late["late"].get<int>(), late["measured"].get<int>());
  EXPECT_EQ(late["honest"].get<bool>(), late["share"].get<double>() <= 0.01) << s["link"].dump();
  // Every message an agent sent took the relay (none went robot to robot).
  for (int h = 0; h < 24; ++h) {
    const nlohmann::json a = ReadJson(dir / ("agent-" + std::to_string(h) + ".json"));
    EXPECT_EQ(a["messages"]["relayed"], a["messages"]["sent"]) << "agent " << h;
  }
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  ExpectNoneLeft(dir);
  Done(dir);
}

// The tank as the world of a process swarm: flotilla-world steps the Bullet
// bodies, latches connectors that meet face to face, publishes every pose;
// the robots' processes keep or release the latches over the bus.
TEST(SwarmTest, TwentyFourProcessesAssembleInTheTank) {
  const fs::path dir = FreshDir("tank");
  // The tank runs a few hundred times real time on one core (a sanitizer
  // build far less): 20x leaves the world time to serve the bus. Ten
  // simulated minutes see some links; a first chain, often but not always.
  const Outcome o = Shell(kBin + " run " + kSrc + "/deploy/scenarios/swarm_tank.textproto --out " + dir.string() +
                          " --domain 40 --rtf 20 --retry 5 --latch-timeout 300 --time-limit 600");
  ASSERT_TRUE(o.code == 0 || o.code == 1) << o.output;  // yield 1, or the time limit
  const nlohmann::json w = ReadJson(dir / "world.json");
  EXPECT_TRUE(w["end"] == "target_yield" || w["end"] == "time_limit") << w["end"];
  EXPECT_GE(w["links"].get<int>(), 1);
  ExpectWrongStructuresOnlyFromStaleFirings(w["faults"]);
  const nlohmann::json s = ReadJson(dir / "summary.json");
  EXPECT_EQ(s["poses"]["robots"], 24) << s["poses"].dump();
  EXPECT_GT(s["poses"]["samples"].get<int>(), 24 * 10);
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  ExpectNoneLeft(dir);
  Done(dir);
}

// SIGKILL one agent that holds a latch: the world notices through
// liveliness, releases its latches, and the 11 left build the chain they
// can (the locked protocol, as the other assembly tests: a plain run's rare
// wrong structure could leave the living no chain to build).
TEST(SwarmTest, AKilledAgentsLatchesAreReleasedAndTheRestAssemble) {
  const fs::path dir = FreshDir("kill");
  constexpr int kDomain = 35;
  deploy::ProcessGroup launcher;
  // At 200x: the world notices a death a lease (1 s wall) later, 200 s
  // simulated, well before the others could finish (at 1000x they
  // sometimes did first). Twelve robots: two chains take every one, so one
  // lost lowers the target to one chain of the 11 living, which comes
  // soon (the 23 living of 24 need three chains: 19,500 s simulated for
  // one run in ten, a tail past the launcher's bound).
  std::vector<std::string> args = kFast;
  args[1] = "200";
  args.insert(args.end(), {"--modules", "12", "--protocol", "locked"});
  ASSERT_TRUE(Launch(launcher, dir, kDomain, args));

  // Watch the robots' status on the bus for the first robot with a bond.
  setenv("CYCLONEDDS_URI", ("file://" + kSrc + "/deploy/cyclonedds.xml").c_str(), 1);
  auto pp = bus::Participant::Create(kDomain);
  ASSERT_TRUE(pp.ok()) << pp.status().message();
  auto reader = pp->Reader(bus::Topic::kRobotStatus, {});
  ASSERT_TRUE(reader.ok());
  int victim = -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (victim < 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    bus::TakeAll<flotilla_dds_RobotStatus>(reader->get(), [&](const flotilla_dds_RobotStatus& s,
                                                              const dds_sample_info_t& info) {
      if (info.valid_data && s.bonded_mask != 0 && victim < 0) victim = static_cast<int>(s.robot_id);
    });
  }
  ASSERT_GE(victim, 0) << "no robot bonded";
  const auto pids = Pids(dir);
  ASSERT_TRUE(pids.count("agent-" + std::to_string(victim)));
  ASSERT_EQ(kill(pids.at("agent-" + std::to_string(victim)), SIGKILL), 0);

  ASSERT_TRUE(launcher.WaitAll(240)) << "the run did not end";
  // The yield the living robots allow, not the run's own: said, and exit 6.
  const std::string said = ReadText(dir / "launcher.log");
  ASSERT_EQ(launcher.children()[0].exit_code, 6) << said;
  EXPECT_NE(said.find("a lowered target yield reached (robots were lost)"), std::string::npos) << said;
  EXPECT_NE(said.find("robots lost: [" + std::to_string(victim) + "]"), std::string::npos) << said;
  const nlohmann::json w = ReadJson(dir / "world.json");
  EXPECT_EQ(w["dead_robots"], nlohmann::json::array({victim}));
  EXPECT_GE(w["released_on_death"].get<int>(), 1);
  EXPECT_EQ(w["target_yield"], 1);
  EXPECT_EQ(w["target_lowered"], true);
  EXPECT_EQ(w["final_yield"], 1);
  // Its partners lost a bond without a rule: they started again, and the
  // history (resets included) replays.
  EXPECT_GE(w["faults"]["label_resets"].get<int>(), 1) << w["faults"].dump();
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  const nlohmann::json s = ReadJson(dir / "summary.json");
  EXPECT_EQ(s["ended_early"], nlohmann::json::array({"agent-" + std::to_string(victim)}));
  ExpectNoneLeft(dir);
  Done(dir);
}

// An agent stopped (SIGSTOP) for 4 s outlives its 1 s lease: given up for
// dead, then back when continued. The locked protocol, as in the other
// real-time assembly tests: plain RGS's rare stale firing could trap the
// swarm short of the target (it did, once in CI, under the sanitizers).
// The run says which: the full target reached (exit 0), or a lowered one
// while the robot was away (exit 6), and a robot that came back is not
// listed as lost.
TEST(SwarmTest, AnAgentStoppedPastItsLeaseIsGivenUpThenTakenBack) {
  const fs::path dir = FreshDir("sigstop");
  constexpr int kDomain = 55;
  deploy::ProcessGroup launcher;
  // The maximum yield takes every robot: the rest can be left in pieces
  // that only unlinks take apart (three 4-chains of 12). At the default
  // unlink rate an unlink fires about once in 28000 s per bond, which
  // outlasted the test's wall limit in one run of three under the
  // sanitizers; here a bond tries one every 20 s.
  ASSERT_TRUE(Launch(launcher, dir, kDomain,
                     {"--rtf", "300", "--retry", "5", "--latch-timeout", "300", "--unlink-rate", "0.05", "--protocol",
                      "locked"}));
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "world.log");
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const auto pids = Pids(dir);
  ASSERT_TRUE(pids.count("agent-5"));
  const pid_t victim = pids.at("agent-5");
  ASSERT_EQ(kill(victim, SIGSTOP), 0);
  std::this_thread::sleep_for(std::chrono::seconds(4));
  kill(victim, SIGCONT);

  ASSERT_TRUE(launcher.WaitAll(300)) << "the run did not end";
  const int code = launcher.children()[0].exit_code;
  const std::string said = ReadText(dir / "launcher.log");
  const nlohmann::json w = ReadJson(dir / "world.json");
  ASSERT_TRUE(w.is_object()) << said;
  // Its lease ran out (once, or again as it came back before its lease held).
  ASSERT_FALSE(w["dead_robots"].empty()) << said;
  for (const nlohmann::json& r : w["dead_robots"]) EXPECT_EQ(r, 5) << said;
  if (w["target_lowered"].get<bool>()) {
    // It ended while the robot was away: a lowered target, said so.
    EXPECT_EQ(code, 6) << said;
    EXPECT_NE(said.find("a lowered target yield reached"), std::string::npos) << said;
  } else {
    EXPECT_EQ(code, 0) << said;
    EXPECT_EQ(w["final_yield"], 4) << said;
    EXPECT_EQ(w["revived_robots"].size(), w["dead_robots"].size()) << said;
    EXPECT_EQ(said.find("robots lost:"), std::string::npos) << said;  // it came back
    EXPECT_NE(said.find("robots given up for dead that came back (a lease missed, not a death: their process lived): [5]"),
              std::string::npos)
        << said;
  }
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  ExpectNoneLeft(dir);
  Done(dir);
}

// SIGTERM (as Ctrl-C) stops every process cleanly: exit 3, a summary, no process left.
TEST(SwarmTest, SigtermStopsEveryProcessCleanly) {
  const fs::path dir = FreshDir("term");
  deploy::ProcessGroup launcher;
  ASSERT_TRUE(Launch(launcher, dir, 36, {"--rtf", "50"}));
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "world.log");
  launcher.Signal(0, SIGTERM);
  ASSERT_TRUE(launcher.WaitAll(30));
  EXPECT_EQ(launcher.children()[0].exit_code, 3);
  const nlohmann::json s = ReadJson(dir / "summary.json");
  EXPECT_EQ(s["exit_code"], 3);
  EXPECT_EQ(s["world"]["end"], "stopped");
  EXPECT_TRUE(s["ended_early"].empty()) << s["ended_early"].dump();
  for (const auto& p : s["processes"]) {
    EXPECT_EQ(p["signal"], 0) << p.dump();  // every one ended by itself, none killed
  }
  ExpectNoneLeft(dir);
  Done(dir);
}

// SIGKILL of the world mid-run: the launcher says so (exit 5), every agent
// goes, and nothing that happened is lost: the recording (written by the
// monitor, which outlives the world) is whole, and the history is rebuilt
// from it and checks.
TEST(SwarmTest, AWorldKilledMidRunLosesNothing) {
  const fs::path dir = FreshDir("world-kill");
  deploy::ProcessGroup launcher;
  ASSERT_TRUE(Launch(launcher, dir, 25, {"--rtf", "200"}));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  // Until a first target formed (the progress line may say 1, or more if
  // several formed between two looks).
  std::string log;
  auto formed = [&] {
    for (const char* y : {"yield 1/", "yield 2/", "yield 3/", "yield 4/"}) {
      if (log.find(y) != std::string::npos) return true;
    }
    return false;
  };
  while (!formed() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    log = ReadText(dir / "launcher.log");
  }
  ASSERT_TRUE(formed()) << log;
  const auto pids = Pids(dir);
  ASSERT_TRUE(pids.count("world"));
  ASSERT_EQ(kill(pids.at("world"), SIGKILL), 0);
  ASSERT_TRUE(launcher.WaitAll(60)) << "the run did not end";
  EXPECT_EQ(launcher.children()[0].exit_code, 5) << ReadText(dir / "launcher.log");
  EXPECT_NE(ReadText(dir / "launcher.log").find("the world died mid-run"), std::string::npos);
  const nlohmann::json s = ReadJson(dir / "summary.json");
  EXPECT_EQ(s["exit_code"], 5);
  EXPECT_EQ(s["recording"]["complete"], true) << s["recording"].dump();
  EXPECT_EQ(s["recording"]["history_from_recording"], true) << s["recording"].dump();
  EXPECT_GT(s["recording"]["messages"]["/flotilla/rule_event"].get<int>(), 0);
  // The launcher saw its world die and stopped every agent at once (exit 3),
  // not left to notice the world gone by themselves (exit 1, seconds later).
  int agents = 0;
  for (const auto& p : s["processes"]) {
    if (p["name"].get<std::string>().rfind("agent-", 0) != 0) continue;
    ++agents;
    EXPECT_EQ(p["signal"], 0) << p;
    EXPECT_EQ(p["exit_code"], 3) << p;
  }
  EXPECT_EQ(agents, 24);
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  EXPECT_NE(check.output.find("every one a valid step"), std::string::npos) << check.output;
  ExpectNoneLeft(dir);
  Done(dir);
}

// An agent that dies before the clock starts: the swarm cannot run, and the
// launcher says so at once (exit 4) instead of waiting out the discovery.
TEST(SwarmTest, AnAgentLostBeforeTheStartFailsTheRunAtOnce) {
  const fs::path dir = FreshDir("startup");
  deploy::ProcessGroup procs;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(Launch(procs, dir, 39));
  // Killed as soon as it is spawned (processes.txt comes only after the
  // last one, by when agent 3 may have been discovered).
  pid_t victim = 0;
  while (victim == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
    victim = ChildWithArgs(procs.children()[0].pid, {"--host", "3"});
    if (victim == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_NE(victim, 0);
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  // Until the launcher ends, or the clock starts: then the kill came after
  // the start (this thread was starved on a loaded host), and the run,
  // which would go on without robot 3, is stopped.
  const auto clock_started = [&] { return ReadText(dir / "world.log").find("clock starts") != std::string::npos; };
  bool ended = false;
  for (int i = 0; i < 200 && !ended && !clock_started(); ++i) ended = procs.WaitAll(0.2);
  if (!ended && clock_started()) {
    procs.SignalAll(SIGTERM);
    ASSERT_TRUE(procs.WaitAll(60));
    GTEST_SKIP() << "the clock started before the kill";
  }
  ASSERT_TRUE(ended) << ReadText(dir / "launcher.log");
  const std::string text = ReadText(dir / "launcher.log");
  if (clock_started()) GTEST_SKIP() << "the clock started before the kill";
  EXPECT_EQ(procs.children()[0].exit_code, 4) << text;
  EXPECT_NE(text.find("agent-3 failed before the run started"), std::string::npos) << text;
  // The launcher stopped the world: it did not wait out the discovery.
  const nlohmann::json w = ReadJson(dir / "world.json");
  EXPECT_EQ(w["end"], "stopped") << w.dump();
  ExpectNoneLeft(dir);
  Done(dir);
}

// A study of process swarms (--runs, --sweep): each run its own processes
// and run folder, seeded seed, seed + 1; study.csv (a row per value and
// level), study.svg and study.json summing them, the agent level beside
// (--compare-agents) with the Kolmogorov-Smirnov test of the two; every
// run's history checks. A bad sweep is refused before anything runs, and a
// study resumed (--resume) keeps the runs it had.
TEST(SwarmTest, AStudySweepsTheLossOverRunsOfProcesses) {
  const fs::path dir = FreshDir("study");
  const Outcome bad = Shell(kBin + " run " + kSrc + "/deploy/scenarios/swarm_chain.textproto --sweep link.los=0,1 --out " +
                            dir.string());
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("unknown key \"link.los\""), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "study.json"));

  const Outcome o = swarm_testing::Run("deploy/scenarios/swarm_chain.textproto", dir, 16,
                        {"--runs", "2", "--sweep", "link.loss=0,0.2", "--target-yield", "1",
                         "--no-record", "--compare-agents"});
  ASSERT_EQ(o.code, 0) << o.output;
  const std::string csv = ReadText(dir / "study.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5) << csv;  // a row per value and level
  EXPECT_EQ(csv.rfind("ruleset,level,link.loss,runs,reached_target_fraction,", 0), 0u) << csv;
  EXPECT_NE(csv.find(",processes,0.2000,2,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",agents,0.2000,2,"), std::string::npos) << csv;
  EXPECT_TRUE(fs::exists(dir / "study.svg"));
  const nlohmann::json j = ReadJson(dir / "study.json");
  ASSERT_EQ(j["values"].size(), 2u);
  std::vector<std::string> seeds;
  for (const nlohmann::json& v : j["values"]) {
    ASSERT_EQ(v["runs"].size(), 2u);
    EXPECT_EQ(v["summary"]["reached_target_fraction"], 1.0);
    // The agent level, seeded as the runs, to the same target yield.
    ASSERT_EQ(v["agents"]["runs"].size(), 2u);
    EXPECT_EQ(v["agents"]["summary"]["reached_target_fraction"], 1.0);
    EXPECT_EQ(v["agents"]["runs"][1]["seed"].get<uint64_t>(), v["agents"]["runs"][0]["seed"].get<uint64_t>() + 1);
    for (const nlohmann::json& r : v["runs"]) {
      const fs::path run = r["run_dir"].get<std::string>();
      EXPECT_EQ(r["exit_code"], 0);
      const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (run / "history.pb").string());
      EXPECT_EQ(check.code, 0) << check.output;
      const std::string plan = ReadText(run / "plan.textproto");
      seeds.push_back(plan.substr(plan.find("seed: "), plan.find('\n', plan.find("seed: ")) - plan.find("seed: ")));
      ExpectNoneLeft(run);
    }
  }
  EXPECT_NE(seeds[0], seeds[1]) << "the runs of one value share a seed";
  EXPECT_EQ(seeds[0], seeds[2]) << "the values' runs are not seeded alike";
  for (const nlohmann::json& v : j["values"]) {
    // The two levels set side by side: the test of one distribution.
    EXPECT_EQ(v["agreement"]["processes_timed"], 2) << v["agreement"].dump();
    EXPECT_TRUE(v["agreement"]["ks_p"].is_number()) << v["agreement"].dump();
  }
  EXPECT_NE(o.output.find("the levels' times to the target, Kolmogorov-Smirnov D"), std::string::npos) << o.output;

  // Again into the same folder: refused, unless --resume, which keeps the
  // runs that ended under the same plan and runs only the new ones.
  const Outcome again = swarm_testing::Run("deploy/scenarios/swarm_chain.textproto", dir, 16,
                                           {"--runs", "2", "--sweep", "link.loss=0,0.2", "--target-yield", "1", "--no-record"});
  EXPECT_EQ(again.code, 2) << again.output;
  EXPECT_NE(again.output.find("already holds a study: give another --out, or --resume"), std::string::npos)
      << again.output;
  const Outcome other = swarm_testing::Run("deploy/scenarios/swarm_chain.textproto", dir, 16,
                                           {"--runs", "2", "--sweep", "link.loss=0,0.2", "--target-yield", "1",
                                            "--no-record", "--encounter-rate", "2", "--resume"});
  EXPECT_EQ(other.code, 2) << other.output;
  EXPECT_NE(other.output.find("a run of another plan"), std::string::npos) << other.output;
  const Outcome more = swarm_testing::Run("deploy/scenarios/swarm_chain.textproto", dir, 16,
                                          {"--runs", "3", "--sweep", "link.loss=0,0.2", "--target-yield", "1",
                                           "--no-record", "--resume"});
  ASSERT_EQ(more.code, 0) << more.output;
  size_t kept = 0;
  for (size_t at = more.output.find("kept from the earlier study"); at != std::string::npos;
       at = more.output.find("kept from the earlier study", at + 1)) {
    ++kept;
  }
  EXPECT_EQ(kept, 4u) << more.output;
  const nlohmann::json k = ReadJson(dir / "study.json");
  for (size_t vi = 0; vi < 2; ++vi) {
    ASSERT_EQ(k["values"][vi]["runs"].size(), 3u);
    EXPECT_EQ(k["values"][vi]["runs"][0], j["values"][vi]["runs"][0]);  // read back as it was
    EXPECT_FALSE(k["values"][vi].contains("agents"));
    const fs::path third = k["values"][vi]["runs"][2]["run_dir"].get<std::string>();
    const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (third / "history.pb").string());
    EXPECT_EQ(check.code, 0) << check.output;
  }
  Done(dir);
}

// Virtual time: the world grants time round by round (agent/PROTOCOL.md),
// so that a run is a function of its seed: two runs of one seed give the
// same history, byte for byte, and summary.json says the delays were exact.

// Runs `scenario` in virtual time once per seed in `seeds` and returns the
// histories; every run ends done, its history checks and it leaves nothing.
std::vector<std::string> VirtualTimeHistories(const std::string& name, const std::string& scenario, int domain,
                                              const std::vector<std::string>& args,
                                              const std::vector<std::string>& seeds) {
  const fs::path dir = FreshDir(name);
  std::vector<std::string> histories;
  for (const std::string& seed : seeds) {
    const fs::path run = dir / ("run-" + std::to_string(histories.size()));
    std::vector<std::string> all = {"--virtual-time", "--no-record", "--seed", seed};
    all.insert(all.end(), args.begin(), args.end());
    const Outcome o = swarm_testing::Run(scenario, run, domain, all);
    EXPECT_EQ(o.code, 0) << o.output;
    if (o.code != 0) return {};
    EXPECT_NE(o.output.find("virtual time: every link delay exact"), std::string::npos) << o.output;
    const nlohmann::json sum = ReadJson(run / "summary.json");
    EXPECT_EQ(sum["time"], "virtual");
    EXPECT_EQ(sum["link"]["delay_honest"], true);
    const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (run / "history.pb").string());
    EXPECT_EQ(check.code, 0) << check.output;
    histories.push_back(ReadText(run / "history.pb"));
    ExpectNoneLeft(run);
  }
  Done(dir);
  return histories;
}

// A lossy, duplicating, reordering link with delays: one seed gives one
// history, another seed another.
TEST(SwarmTest, VirtualTimeRunsAreAFunctionOfTheirSeed) {
  const std::vector<std::string> h = VirtualTimeHistories(
      "virtual", "tests/swarm/chain4_8.textproto", 17,
      {"--link-delay", "uniform:0.2,1", "--loss", "0.2", "--duplication", "0.1", "--reordering", "0.2"},
      {"3", "3", "4"});
  ASSERT_EQ(h.size(), 3u);
  EXPECT_EQ(h[0], h[1]) << "one seed, two histories";
  EXPECT_NE(h[0], h[2]) << "two seeds, one history";
}

// A run whose link messages come later than its bound says so while it
// runs and in its report: a bound no bus keeps (1 us of wall time beyond
// the delay) makes every hop late. Six wall seconds (300 s at 50x), so
// that the robots' counts reach the world's status while it runs.
TEST(SwarmTest, ARunWhoseHopsAreLateSaysSoWhileItRuns) {
  const fs::path dir = FreshDir("late");
  const Outcome o = Shell(kBin + " run " + kSrc + "/tests/swarm/chain4_8.textproto --out " + dir.string() +
                          " --domain 59 --rtf 50 --time-limit 300 --no-record --late-hop-ms 0.001");
  ASSERT_TRUE(o.code == 0 || o.code == 1) << o.output;
  EXPECT_NE(o.output.find("flotilla run: delays not honest: 100 % of hops more than 0.001 ms late so far"),
            std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find("warning: delays not honest: 100 % of hops more than 0.001 ms late"), std::string::npos)
      << o.output;
  const nlohmann::json s = ReadJson(dir / "summary.json");
  const nlohmann::json& late = s["link"]["late_hops"];
  EXPECT_EQ(late["honest"], false) << late.dump();
  EXPECT_EQ(late["late"], late["measured"]) << late.dump();
  EXPECT_GT(late["measured"].get<int>(), 100) << late.dump();
  EXPECT_DOUBLE_EQ(late["bound_wall_s"].get<double>(), 1e-6);
  ExpectNoneLeft(dir);
  Done(dir);
}

// A study side by side (--jobs 2, each run on a leased domain) is the
// study one at a time: in virtual time every run is a function of its seed,
// so each run's history is the same byte for byte, and so are the tables.
// A --jobs above 1 that runs cannot share (a fixed domain) is refused.
TEST(SwarmTest, AStudySideBySideIsTheStudyOneAtATime) {
  const fs::path dir = FreshDir("jobs");
  const std::string study = kBin + " run " + kSrc + "/tests/swarm/chain4_8.textproto --virtual-time --runs 3 " +
                            "--link-delay const:1 --target-yield 1 --no-record --out ";
  const Outcome refused = Shell(study + (dir / "refused").string() + " --jobs 2 --domain 59");
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_NE(refused.output.find("--jobs 2: runs side by side cannot share a fixed DDS domain"), std::string::npos)
      << refused.output;
  const Outcome apart = Shell(study + (dir / "apart").string() + " --jobs 2");
  ASSERT_EQ(apart.code, 0) << apart.output;
  EXPECT_NE(apart.output.find("2 side by side (--jobs)"), std::string::npos) << apart.output;
  const Outcome alone = Shell(study + (dir / "alone").string() + " --jobs 1");
  ASSERT_EQ(alone.code, 0) << alone.output;
  EXPECT_NE(alone.output.find("one after another (--jobs)"), std::string::npos) << alone.output;
  for (int j = 0; j < 3; ++j) {
    const std::string run = "run-" + std::to_string(j);
    const std::string h = ReadText(dir / "apart" / run / "history.pb");
    EXPECT_FALSE(h.empty()) << run;
    EXPECT_EQ(h, ReadText(dir / "alone" / run / "history.pb")) << run << ": another history side by side";
    EXPECT_TRUE(fs::exists(dir / "apart" / run / "report.txt")) << run;
    ExpectNoneLeft(dir / "apart" / run);
  }
  // The tables but for the wall seconds.
  const nlohmann::json a = ReadJson(dir / "apart" / "study.json"), b = ReadJson(dir / "alone" / "study.json");
  ASSERT_EQ(a["values"].size(), 1u);
  for (const char* k : {"runs", "reached_target_fraction", "final_yield_mean", "target_yield_time_mean_s",
                        "wrong_structures_per_run", "aborted_per_run"}) {
    EXPECT_EQ(a["values"][0]["summary"][k], b["values"][0]["summary"][k]) << k;
  }
  Done(dir);
}

// 24 processes on the cross (four connectors used, two update cascades).
TEST(SwarmTest, VirtualTimeTwentyFourProcessesBuildTheCrossAlike) {
  const std::vector<std::string> h =
      VirtualTimeHistories("virtual-cross", "deploy/scenarios/swarm_cross.textproto", 18,
                           {"--link-delay", "uniform:0.2,1", "--loss", "0.2", "--target-yield", "1"}, {"1", "1"});
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0], h[1]) << "one seed, two histories";
}

// The Bullet tank with 12 processes, the world stepping its physics
// between rounds. (Twelve modules meet less often than the scenario's 24:
// its 1,800 s are not always enough for a first chain.)
TEST(SwarmTest, VirtualTimeInTheTankRunsAlike) {
  const std::vector<std::string> h =
      VirtualTimeHistories("virtual-tank", "deploy/scenarios/swarm_tank.textproto", 20,
                           {"--modules", "12", "--target-yield", "1", "--time-limit", "20000"}, {"1", "1"});
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0], h[1]) << "one seed, two histories";
}

// The locked protocol with real processes, in virtual time: over a 2 s,
// lossy, duplicating link, two runs of one seed give one history, it checks,
// and no rule fired on a stale label.
TEST(SwarmTest, TheLockedProtocolRunsInVirtualTime) {
  const fs::path dir = FreshDir("locked");
  std::vector<std::string> histories;
  for (int i = 0; i < 2; ++i) {
    const fs::path run = dir / ("run-" + std::to_string(i));
    const Outcome o = swarm_testing::Run("tests/swarm/chain4_8.textproto", run, 21,
                                         {"--virtual-time", "--protocol", "locked", "--link-delay", "const:2", "--loss",
                                          "0.2", "--duplication", "0.1", "--reordering", "0.1", "--no-record",
                                          "--seed", "5"});
    ASSERT_EQ(o.code, 0) << o.output;
    EXPECT_NE(o.output.find("locked protocol"), std::string::npos) << o.output;
    const nlohmann::json sum = ReadJson(run / "summary.json");
    EXPECT_EQ(sum["protocol"], "locked");
    EXPECT_EQ(sum["world"]["faults"]["wrong_structures"], 0);
    EXPECT_EQ(sum["world"]["faults"]["stale_firings"], 0);
    const Outcome check = Shell(kBin + " check --max-disagreement 600 " + (run / "history.pb").string());
    EXPECT_EQ(check.code, 0) << check.output;
    histories.push_back(ReadText(run / "history.pb"));
    ExpectNoneLeft(run);
  }
  EXPECT_EQ(histories[0], histories[1]) << "one seed, two histories";
  Done(dir);
}

// An independent DDS implementation reads the bus: a Fast DDS subscriber
// (types by fastddsgen from the same IDL) hears the status of all 24 robots.
TEST(SwarmTest, FastDdsReadsTheRobotStatusOfARunningSwarm) {
  const fs::path dir = FreshDir("fastdds");
  deploy::ProcessGroup procs;
  ASSERT_TRUE(Launch(procs, dir, 38, {"--rtf", "20"}));
  // Debian's Fast DDS 2.9 deletes its StatisticsReaderImpl through a base of
  // another size on teardown; under the sanitizer build that one (not ours)
  // is let pass.
  const Outcome o = Shell("ASAN_OPTIONS=new_delete_type_mismatch=0 " + std::string(FASTDDS_READER) + " 38 24 60");
  procs.Signal(0, SIGTERM);
  ASSERT_TRUE(procs.WaitAll(30));
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("type flotilla::dds::RobotStatus"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("heard 24 of 24 robots"), std::string::npos) << o.output;
  EXPECT_EQ(procs.children()[0].exit_code, 3) << "signal " << procs.children()[0].signal;
  ExpectNoneLeft(dir);
  Done(dir);
}

}  // namespace
}  // namespace flotilla
