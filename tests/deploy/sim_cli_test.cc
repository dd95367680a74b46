// `flotilla sim` as a user runs it.
#include <gtest/gtest.h>

#include "monitor/mcap_reader.h"
#include "tests/deploy/flotilla_process.h"

namespace {

using namespace flotilla::testing;

TEST(SimCliTest, CompareWritesCsvAndSvg) {
  const std::string csv = TempDir() + "/y.csv", svg = TempDir() + "/y.svg";
  const Result r = Flotilla("sim --target " + kChain + " --compare rgs,linchpin --runs 8 --steps 20000 --csv " + csv +
                            " --svg " + svg);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("rgs S_max 2: 8 runs"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("linchpin: 8 runs"), std::string::npos) << r.out;
  const std::string table = Slurp(csv);
  EXPECT_EQ(table.rfind("ruleset,step,runs,mean,sd,q10,q50,q90\n", 0), 0u);
  EXPECT_NE(table.find("\nlinchpin,20000,8,"), std::string::npos);
  const std::string plot = Slurp(svg);
  EXPECT_EQ(plot.rfind("<svg", 0), 0u);
  EXPECT_NE(plot.find("linchpin (mean, 10-90 %)"), std::string::npos);
  EXPECT_TRUE(r.err.empty()) << "no progress bar when stderr is not a terminal: " << r.err;
}

TEST(SimCliTest, SameSeedSameCsvWhateverTheThreads) {
  const std::string one = TempDir() + "/t1.csv", two = TempDir() + "/t2.csv";
  const std::string common = "sim " + Source("deploy/scenarios/paper_cross.textproto") + " --runs 10 --steps 20000 ";
  ASSERT_EQ(Flotilla(common + "--threads 1 --csv " + one).code, 0);
  ASSERT_EQ(Flotilla(common + "--threads 2 --csv " + two).code, 0);
  EXPECT_EQ(Slurp(one), Slurp(two));
  EXPECT_FALSE(Slurp(one).empty());
}

TEST(SimCliTest, JsonSummary) {
  const Result r = Flotilla("sim --target " + kChain + " --runs 4 --steps 5000 --format json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"format\": \"flotilla.sim.v1\""), std::string::npos);
  EXPECT_NE(r.out.find("\"reached_max_fraction\""), std::string::npos);
}

TEST(SimCliTest, ScenarioErrorsNameTheirPlace) {
  const std::string bad = Write("bad_scenario.textproto", "target_file: \"" + kChain + "\"\nmodules: 1\n");
  Result r = Flotilla("sim " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(bad + ":2:1: a swarm needs at least 2 modules"), std::string::npos) << r.err;
  const std::string unknown = Write("unknown.textproto", "target_file: \"x\"\nrobots: 24\n");
  r = Flotilla("sim " + unknown);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(unknown + ":2:"), std::string::npos) << r.err;
  r = Flotilla("sim --target " + kChain + " --mode stirred");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown mode \"stirred\""), std::string::npos) << r.err;
  r = Flotilla("sim --runs 3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no target"), std::string::npos) << r.err;
}

TEST(SimCliTest, RulesetFileIsCheckedBeforeRunning) {
  const std::string rs = Write("never.textproto",
                               "connectors: 4\ntarget { connectors: 4 module { x: 0 y: 0 } module { x: 1 y: 0 } "
                               "bond { a: 0 b: 1 } }\nrule { kind: LINK l1 { a: 0 h: 0 } l2 { a: 9 h: 1 } "
                               "r1 { a: 1 h: 1 } r2 { a: 2 h: 1 } }\n");
  const Result r = Flotilla("sim --ruleset " + rs + " --runs 2 --steps 100");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(rs + ":3:1: rule 0 reads label 9, which no rule ever produces"), std::string::npos) << r.err;
}

TEST(SimCliTest, RulesetFileFromSynth) {
  const std::string rs = TempDir() + "/chain_rgs.textproto";
  ASSERT_EQ(Flotilla("synth " + kChain + " -o " + rs).code, 0);
  const Result r = Flotilla("sim --ruleset " + rs + " --runs 4 --steps 30000");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("chain_rgs: 4 runs"), std::string::npos) << r.out;
}

TEST(SimCliTest, CtrlCKeepsWhatFinished) {
  const std::string csv = TempDir() + "/int.csv", err = TempDir() + "/int.err";
  // A long ensemble, interrupted once it has started (its first log line is
  // on stderr): the command stops cleanly and reports what finished.
  const std::string cmd = std::string("( ") + FLOTILLA_BIN + " --log-level info sim --target " + kChain +
                          " --runs 400 --steps 2000000 --threads 1 --csv " + csv + " > " + TempDir() +
                          "/int.out 2> " + err + " & pid=$!; for i in $(seq 600); do grep -q runs " + err +
                          " 2>/dev/null && break; sleep 0.05; done; sleep 0.3; kill -INT $pid; wait $pid; echo $? > " +
                          TempDir() + "/int.code )";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(Slurp(TempDir() + "/int.code"), "1\n") << Slurp(err);
  EXPECT_NE(Slurp(err).find("interrupted"), std::string::npos) << Slurp(err);
  EXPECT_EQ(Slurp(csv).rfind("ruleset,step", 0), 0u);
}

}  // namespace

namespace {

using namespace flotilla::testing;

TEST(AgentsCliTest, HistoryWrittenAndChecked) {
  const std::string h = TempDir() + "/hist.pb";
  Result r = Flotilla("sim --target " + Source("deploy/targets/cross6.textproto") +
                      " --level agents --runs 4 --steps 20000 --encounter-rate 0.2 --link-delay uniform:0.05,0.2"
                      " --loss 0.2 --duplication 0.2 --reordering 0.2 --retry 0.25 --history " + h);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("robots (agent level)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("simulated time to the maximum yield"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stale-label firings"), std::string::npos) << r.out;
  r = Flotilla("check " + h);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("checked 4 run(s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("every one a valid step"), std::string::npos) << r.out;
}

TEST(AgentsCliTest, CheckRejectsWhatIsNotAHistory) {
  const std::string bad = Write("not_history.pb", "hello");
  const Result r = Flotilla("check " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not a flotilla history (history.pb) nor a recording (MCAP)"), std::string::npos) << r.err;
  EXPECT_EQ(Flotilla("check /nonexistent.pb").code, 2);
  // An empty file parses as an empty message: it is said to be empty, and
  // what check takes, not that "the ruleset has no target".
  const Result empty = Flotilla("check " + Write("empty.mcap", ""));
  EXPECT_EQ(empty.code, 2);
  EXPECT_NE(empty.err.find("an empty file, not a flotilla history"), std::string::npos) << empty.err;
  EXPECT_NE(empty.err.find("takes a run folder's history.pb or recording.mcap"), std::string::npos) << empty.err;
  EXPECT_EQ(empty.err.find("no 'target'"), std::string::npos) << empty.err;
}

TEST(AgentsCliTest, SweepWritesOneRowPerValue) {
  const std::string csv = TempDir() + "/sweep.csv", svg = TempDir() + "/sweep.svg";
  const Result r = Flotilla("sim --target " + Source("deploy/targets/chain6.textproto") +
                            " --level agents --runs 2 --steps 5000 --encounter-rate 0.4 --sweep link.delay=0,0.5,2"
                            " --csv " + csv + " --svg " + svg);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string table = Slurp(csv);
  EXPECT_EQ(table.rfind("ruleset,link.delay,runs,reached_max_fraction,final_yield_mean,max_yield_time_mean_s", 0), 0u)
      << table;
  EXPECT_NE(table.find("\nrgs S_max 2,2.0000,2,"), std::string::npos) << table;
  EXPECT_EQ(Slurp(svg).rfind("<svg", 0), 0u);
}

TEST(AgentsCliTest, AgentOptionsAreChecked) {
  const std::string chain = Source("deploy/targets/chain6.textproto");
  Result r = Flotilla("sim --target " + chain + " --level agents --link-delay fast");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("delay \"fast\""), std::string::npos) << r.err;
  r = Flotilla("sim --target " + chain + " --level agents --loss 1.5");
  EXPECT_EQ(r.code, 2);
  r = Flotilla("sim --target " + chain + " --level robots");
  EXPECT_EQ(r.code, 2);
  r = Flotilla("sim --target " + chain + " --sweep link.delay=0,1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("needs the agent level"), std::string::npos) << r.err;
  r = Flotilla("sim --target " + chain + " --level agents --sweep link.colour=1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown key"), std::string::npos) << r.err;
}

}  // namespace

namespace {

// `flotilla sim --record`: one in-process run as the recording a swarm of
// processes makes, in the well-mixed world and in the tank; it checks, and
// holds the channels a replay and Foxglove need.
TEST(SimCliTest, AnInProcessRunRecordsAsTheSwarmDoes) {
  const std::string wm = TempDir() + "/sim.mcap", tank = TempDir() + "/sim-tank.mcap";
  Result r = Flotilla("sim --target " + kChain + " --level agents --runs 2 --steps 20000 --record " + wm);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("recorded run 0 of rgs S_max 2 into " + wm), std::string::npos) << r.out;
  r = Flotilla("check " + wm);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("every one a valid step"), std::string::npos) << r.out;
  auto reader = flotilla::monitor::McapReader::Open(wm);
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  EXPECT_TRUE((*reader)->integrity().complete);
  for (const char* t : {"/flotilla/run", "/flotilla/robot_status", "/flotilla/rule_event", "/flotilla/world_status",
                        "/flotilla/snapshot"}) {
    EXPECT_TRUE((*reader)->ChannelByTopic(t).has_value()) << t;
  }
  r = Flotilla("sim " + Source("deploy/scenarios/tank_chain.textproto") + " --runs 1 --duration 120 --record " + tank);
  ASSERT_EQ(r.code, 0) << r.err;
  auto t = flotilla::monitor::McapReader::Open(tank);
  ASSERT_TRUE(t.ok());
  for (const char* topic : {"/flotilla/pose", "/tank/scene"}) {
    const auto ch = (*t)->ChannelByTopic(topic);
    ASSERT_TRUE(ch.has_value()) << topic;
    EXPECT_GT((*t)->statistics().channel_message_counts.at(*ch), 1000u) << topic;  // 10 a simulated second
  }
  r = Flotilla("sim " + Source("deploy/scenarios/paper_chain.textproto") + " --record " + wm);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--record needs the agent level"), std::string::npos) << r.err;
}

}  // namespace
