// One swarm over three hosts (network namespaces with an sshd each, through
// the real ssh launcher), its world on a host of its own: it assembles,
// every file comes back and every process on every host is gone
// afterwards; a host cut off past the robots' lease, and past DDS's
// participant lease with its agents started again fresh, rejoins; the
// world killed on its host mid-run takes every host's agents with it;
// a host that cannot be reached, has no flotilla or another version, and a
// bad hosts file each fail before anything starts.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <regex>
#include <set>

#include "flotilla.pb.h"
#include "monitor/mcap_reader.h"
#include "monitor/recorder.h"
#include "tests/swarm/netns_lab.h"
#include "tests/swarm/swarm_harness.h"

namespace flotilla::swarm_testing {
namespace {

const std::string kInstall = fs::path(kBin).parent_path().string();

// The robots whose status a recording holds.
std::set<uint32_t> RobotsRecorded(const fs::path& mcap) {
  std::set<uint32_t> robots;
  auto r = monitor::McapReader::Open(mcap.string());
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return robots;
  const std::optional<uint16_t> ch = (*r)->ChannelByTopic(monitor::topics::kRobotStatus);
  if (!ch) return robots;
  const Status st = (*r)->ForEach([&](const monitor::mcap::Message& m) {
    pb::RobotStatus s;
    if (m.channel_id == *ch && s.ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) robots.insert(s.robot_id());
    return true;
  });
  EXPECT_TRUE(st.ok()) << st;
  return robots;
}

class HostsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (auto why = NetnsLab::Unavailable()) GTEST_SKIP() << "no namespace lab here: " << *why;
    lab_ = std::make_unique<NetnsLab>(3);
    if (!lab_->ok()) GTEST_SKIP() << "no namespace lab here: " << lab_->error();
  }

  // `flotilla run` in host a's namespace.
  Outcome RunIn(const fs::path& hosts, const fs::path& out, int domain, const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = kFast;
    args.insert(args.end(), extra.begin(), extra.end());
    return Shell(lab_->In(0, kBin + " run " + kSrc + "/deploy/scenarios/swarm_chain.textproto --hosts " +
                                 hosts.string() + " --out " + out.string() + " --domain " + std::to_string(domain) +
                                 Join(args)));
  }

  // `flotilla run` over the lab's hosts in the background, into `dir`.
  bool LaunchIn(deploy::ProcessGroup& g, const fs::path& dir, int domain, const std::vector<std::string>& extra,
                const std::string& world_host = "", const std::string& monitor_host = "") {
    const fs::path hosts = lab_->WriteHosts("hosts.textproto", kInstall, world_host, monitor_host);
    fs::create_directories(dir);
    std::vector<std::string> argv = {"/usr/sbin/ip", "netns", "exec", lab_->ns(0), kBin, "run",
                                     kSrc + "/deploy/scenarios/swarm_chain.textproto", "--hosts", hosts.string(),
                                     "--out", dir.string(), "--domain", std::to_string(domain)};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return g.Spawn("flotilla run", argv, (dir / "launcher.log").string()).ok();
  }

  // No process in any host, and no folder of this run (`dir`'s run id:
  // flotilla-HOST-RUNID-*) on b or c; any run's without a run folder.
  // (Another run's, killed on this machine before, is not this test's.)
  void ExpectEveryHostEmpty(const fs::path& dir = {}) {
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(lab_->Processes(i).empty()) << "processes left in " << lab_->ns(i);
    std::string run;
    std::smatch m;
    const std::string plan = dir.empty() ? std::string() : ReadText(dir / "plan.textproto");
    if (std::regex_search(plan, m, std::regex("run_id: ([0-9]+)"))) run = m[1].str() + "-";
    for (const auto& e : fs::directory_iterator(fs::temp_directory_path())) {
      for (const std::string host : {"flotilla-b-", "flotilla-c-"}) {
        EXPECT_NE(e.path().filename().string().rfind(host + run, 0), 0u) << e.path() << " is left on a host";
      }
    }
  }

  // Host `name`'s robots (summary.json's "hosts"): given up by the world
  // and back again, no others.
  static void ExpectGivenUpAndBack(const nlohmann::json& sum, const std::string& name) {
    std::set<int> robots, dead, back;
    for (const auto& h : sum["hosts"]) {
      if (h["name"] != name) continue;
      for (int r = h["first_robot"]; r < h["first_robot"].get<int>() + h["robots"].get<int>(); ++r) robots.insert(r);
    }
    ASSERT_FALSE(robots.empty());
    for (int r : sum["world"]["dead_robots"]) dead.insert(r);
    for (int r : sum["world"]["revived_robots"]) back.insert(r);
    EXPECT_EQ(dead, robots) << sum["world"].dump();
    EXPECT_EQ(back, robots) << sum["world"].dump();
  }

  std::unique_ptr<NetnsLab> lab_;
};

// The launcher on host a, the world on host b, the monitor (the recording
// and the dashboard, forwarded to a over ssh) on host c; another monitor
// of the run folder on a.
TEST_F(HostsTest, ASwarmOverThreeHostsWithItsWorldAndMonitorOnOthersAssemblesAndLeavesNothingBehind) {
  const fs::path dir = FreshDir("hosts");
  deploy::ProcessGroup g;
  // Two of the four chains: every process on every host takes part long
  // before the last chain's long tail (tests/swarm/swarm_test.cc).
  std::vector<std::string> args = kFast;
  args.insert(args.end(), {"--target-yield", "2", "--dashboard=0"});
  ASSERT_TRUE(LaunchIn(g, dir, 14, args, "b", "c"));
  // A monitor of the run folder on the launcher's host beside the run's
  // own on c (`flotilla monitor RUN_DIR`, as a user starts one to look in):
  // the agents of every host peer this host's observer indexes too.
  deploy::ProcessGroup extra;
  const fs::path late_dir = FreshDir("hosts-late"), late = late_dir / "late.mcap";
  fs::create_directories(late_dir);
  const auto folder_ready = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!(fs::exists(dir / "plan.textproto") && fs::exists(dir / "dds-observer-3.xml")) &&
         std::chrono::steady_clock::now() < folder_ready) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(extra
                  .Spawn("flotilla monitor",
                         {"/usr/sbin/ip", "netns", "exec", lab_->ns(0), kBin, "monitor", dir.string(), "--no-web",
                          "--record", late.string()},
                         (late.parent_path() / "monitor.log").string())
                  .ok());
  // The dashboard, from the launcher's host, through the forward (a
  // loopback URL, as on one machine).
  auto dashboard_url = [&dir]() -> std::string {
    const std::string log = ReadText(dir / "launcher.log"), said = "  dashboard http://127.0.0.1:";
    const size_t at = log.find(said), end = at == std::string::npos ? at : log.find('\n', at);
    return end == std::string::npos ? "" : log.substr(at + 12, end - at - 12);
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (dashboard_url().empty() && g.running() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const std::string url = dashboard_url();
  ASSERT_FALSE(url.empty()) << ReadText(dir / "launcher.log");
  const Outcome page = Shell(lab_->In(0, "/usr/bin/curl -s --max-time 5 '" + url + "'"));
  EXPECT_NE(page.output.find("<title>flotilla monitor</title>"), std::string::npos) << page.output;
  ASSERT_TRUE(g.WaitAll(120)) << "the launcher did not end";
  extra.SignalAll(SIGTERM);
  ASSERT_TRUE(extra.WaitAll(15)) << "the extra monitor did not stop";
  const std::string log = ReadText(dir / "launcher.log");
  ASSERT_EQ(g.children()[0].exit_code, 0) << log;
  EXPECT_NE(log.find("on 3 hosts (the world on b, the monitor on c)"), std::string::npos) << log;
  // It heard every robot of every host.
  EXPECT_EQ(RobotsRecorded(late).size(), 24u) << ReadText(late.parent_path() / "monitor.log");
  const nlohmann::json sum = ReadJson(dir / "summary.json");
  ASSERT_EQ(sum["hosts"].size(), 3u);
  int placed = 0;
  for (const auto& h : sum["hosts"]) {
    EXPECT_GT(h["processes"].get<int>(), 0) << h;
    EXPECT_FALSE(h.value("session_lost", false)) << h;
    EXPECT_EQ(h["world"], h["name"] == "b") << h;
    EXPECT_EQ(h["monitor"], h["name"] == "c") << h;
    placed += h["processes"].get<int>();
  }
  EXPECT_EQ(placed, 24);
  // The world's and the monitor's ends as their hosts told them, and
  // their files sent back.
  std::map<std::string, std::string> roles;
  for (const auto& p : sum["processes"]) {
    if (p["name"] != "world" && p["name"] != "monitor") continue;
    roles[p["name"]] = p["host"];
    EXPECT_EQ(p["exit_code"], 0) << p;
  }
  EXPECT_EQ(roles, (std::map<std::string, std::string>{{"monitor", "c"}, {"world", "b"}})) << sum["processes"].dump();
  for (const char* f : {"world.log", "world.json", "history.pb", "monitor.log", "recording.mcap"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  EXPECT_FALSE(fs::exists(dir / "monitor.url"));
  EXPECT_GE(sum["world"]["final_yield"].get<int>(), 2) << sum["world"].dump();
  // Every process's log and report is in the one run folder, from every host.
  std::set<std::string> hosts_seen;
  for (const auto& p : sum["processes"]) {
    if (p["name"].get<std::string>().rfind("agent-", 0) != 0) continue;
    EXPECT_EQ(p["exit_code"], 0) << p;
    hosts_seen.insert(p["host"].get<std::string>());
    EXPECT_TRUE(fs::exists(dir / (p["name"].get<std::string>() + ".json"))) << p;
    EXPECT_TRUE(fs::exists(dir / (p["name"].get<std::string>() + ".log"))) << p;
  }
  EXPECT_EQ(hosts_seen, (std::set<std::string>{"a", "b", "c"}));
  ExpectNoneLeft(dir);
  EXPECT_GT(sum["link"]["messages"]["delivered"].get<uint64_t>(), 0u);
  // Every link message is relayed by the world (two crossings of the
  // bridge): at 1000x a 10 ms wall hop is 10 s simulated, so the bound on
  // disagreeing ends is 120 simulated seconds, as the single-host swarm
  // tests at high factors have it (the default 10 s failed once).
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  // The recording made on host c reads back whole, its history rebuilt.
  const Outcome recorded = Shell(kBin + " check --max-disagreement 120 " + (dir / "recording.mcap").string());
  EXPECT_EQ(recorded.code, 0) << recorded.output;
  ExpectEveryHostEmpty(dir);
  Done(dir);
  if (!::testing::Test::HasFailure()) fs::remove_all(late_dir);
}

// The world on host b, under DDS Security (each host is sent its own
// processes' credentials, the world's host the world's), killed there once
// a target formed (netns shares the pid space: the pid its host reported
// is the one to kill).
TEST_F(HostsTest, AWorldKilledOnItsHostMidRunTakesEveryHostsAgentsWithIt) {
  const fs::path dir = FreshDir("hosts-world");
  deploy::ProcessGroup g;
  ASSERT_TRUE(LaunchIn(g, dir, 15, {"--rtf", "100", "--secure"}, "b"));
  // Until a first target formed, the clock surely running.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  auto formed = [&] {
    const std::string log = ReadText(dir / "launcher.log");
    for (const char* y : {"yield 1/", "yield 2/", "yield 3/", "yield 4/"}) {
      if (log.find(y) != std::string::npos) return true;
    }
    return false;
  };
  while (!formed() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(formed()) << ReadText(dir / "launcher.log");
  const auto pids = Pids(dir);
  ASSERT_TRUE(pids.count("world")) << ReadText(dir / "processes.txt");
  const std::vector<pid_t> on_b = lab_->Processes(1);
  ASSERT_NE(std::find(on_b.begin(), on_b.end(), pids.at("world")), on_b.end()) << "the world is not on host b";
  kill(pids.at("world"), SIGKILL);
  ASSERT_TRUE(g.WaitAll(60)) << "the launcher did not end";
  EXPECT_EQ(g.children()[0].exit_code, 5) << ReadText(dir / "launcher.log");
  // Every agent, on every host, ended with the world: stopped by its host
  // as the launcher learnt of the world's end (exit 3), or by itself when
  // the world's clock went (exit 1); never killed.
  const nlohmann::json sum = ReadJson(dir / "summary.json");
  int agents = 0;
  for (const auto& p : sum["processes"]) {
    const std::string name = p["name"];
    if (name.rfind("agent-", 0) != 0) continue;
    ++agents;
    EXPECT_EQ(p["signal"], 0) << p;
    EXPECT_TRUE(p["exit_code"] == 3 || p["exit_code"] == 1) << p;
  }
  EXPECT_EQ(agents, 24);
  EXPECT_NE(ReadText(dir / "launcher.log").find("the world died mid-run (Killed)"), std::string::npos)
      << ReadText(dir / "launcher.log");
  EXPECT_TRUE(fs::exists(dir / "world.log"));  // sent back by its host
  EXPECT_TRUE(fs::exists(dir / "security" / "ca.pem"));
  ExpectEveryHostEmpty(dir);
  Done(dir);
}

// Host c's link cut for four wall seconds (four of the robots' 1 s
// leases, under the 10 s a DDS participant takes to be given up): the world
// gives its robots up and releases their latches, the rest go on; healed,
// they are back, and the history checks.
TEST_F(HostsTest, AHostCutOffPastTheLeaseIsGivenUpAndRejoinsWhenHealed) {
  const fs::path dir = FreshDir("hosts-cut");
  deploy::ProcessGroup g;
  ASSERT_TRUE(LaunchIn(g, dir, 9, {"--rtf", "100", "--time-limit", "1200", "--target-yield", "4", "--retry", "5",
                                   "--latch-timeout", "300"}));
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "launcher.log");
  std::this_thread::sleep_for(std::chrono::seconds(1));
  ASSERT_TRUE(lab_->Cut(2));
  std::this_thread::sleep_for(std::chrono::seconds(4));
  ASSERT_TRUE(lab_->Heal(2));
  ASSERT_TRUE(g.WaitAll(120)) << "the launcher did not end";
  const int code = g.children()[0].exit_code;
  // The whole target (never lowered: the run must outlast the cut), or the
  // time limit first: each a run that went on.
  EXPECT_TRUE(code == 0 || code == 1) << code << "\n" << ReadText(dir / "launcher.log");
  const nlohmann::json sum = ReadJson(dir / "summary.json");
  ExpectGivenUpAndBack(sum, "c");
  // None of the other hosts' agents noticed more than a lost peer.
  for (const auto& p : sum["processes"]) {
    if (p["name"].get<std::string>().rfind("agent-", 0) == 0) {
      EXPECT_EQ(p["signal"], 0) << p;
    }
  }
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  ExpectEveryHostEmpty(dir);
  Done(dir);
}

// Host c cut off for 20 s, past DDS's own participant lease (10 s), with
// `--restart fresh`: its agents see the world's clock gone and end (the
// lease and their 5 s grace), `flotilla host` there starts them again a
// robot's lease and a second later, and they wait through the cut; healed,
// the world takes each new process for its slot, and c's robots are back
// with their initial labels and no bonds. The target stays the whole
// swarm's (never lowered under restart), so the run outlasts the cut: it
// ends at its time limit (36 s wall), or at the whole target once c is back.
TEST_F(HostsTest, AHostCutOffPastTheParticipantLeaseComesBackAsFreshRobots) {
  const fs::path dir = FreshDir("hosts-long-cut");
  deploy::ProcessGroup g;
  ASSERT_TRUE(LaunchIn(g, dir, 58, {"--rtf", "100", "--time-limit", "3600", "--retry", "5", "--latch-timeout", "300",
                                    "--restart", "fresh"}));
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "launcher.log");
  std::this_thread::sleep_for(std::chrono::seconds(1));
  ASSERT_TRUE(lab_->Cut(2));
  std::this_thread::sleep_for(std::chrono::seconds(20));
  ASSERT_TRUE(lab_->Heal(2));
  ASSERT_TRUE(g.WaitAll(180)) << "the launcher did not end";
  const int code = g.children()[0].exit_code;
  // The whole target, or the time limit first: a run that went on.
  EXPECT_TRUE(code == 0 || code == 1) << code << "\n" << ReadText(dir / "launcher.log");
  const nlohmann::json sum = ReadJson(dir / "summary.json");
  ExpectGivenUpAndBack(sum, "c");
  int c_processes = 0;
  for (const auto& h : sum["hosts"]) {
    if (h["name"] == "c") c_processes = h["processes"].get<int>();
  }
  const nlohmann::json world = ReadJson(dir / "world.json");
  EXPECT_EQ(world["restarted_processes"], c_processes) << world.dump();
  EXPECT_EQ(world["target_lowered"], false);
  // c's agents ended by themselves, each once, and were started again.
  std::map<std::string, int> runs;
  for (const auto& p : sum["processes"]) {
    if (p["host"] == "c") ++runs[p["name"].get<std::string>()];
  }
  EXPECT_EQ(static_cast<int>(runs.size()), c_processes);
  for (const auto& [name, n] : runs) {
    EXPECT_EQ(n, 2) << name;
    EXPECT_NE(ReadText(dir / (name + ".log")).find("the world's clock is gone"), std::string::npos) << name;
  }
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  ExpectEveryHostEmpty(dir);
  Done(dir);
}

TEST_F(HostsTest, AHostUnreachableWithoutFlotillaOrOfAnotherVersionFailsBeforeAnythingStarts) {
  // Host b has no flotilla, host c is nobody's address.
  fs::path hosts = lab_->WriteHosts("bad.textproto", "/nowhere/bin");
  {
    std::string text = ReadText(hosts);
    const std::string c = "address: \"" + lab_->address(2) + "\"";
    text.replace(text.find(c), c.size(), "address: \"" + lab_->nobody() + "\"");
    std::ofstream(hosts) << text;
  }
  const fs::path dir = FreshDir("hosts-bad");
  Outcome o = RunIn(hosts, dir, 14);
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.output.find("host b (root@" + lab_->address(1) + ":2222) has no flotilla at /nowhere/bin/flotilla"),
            std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find("host c (root@" + lab_->nobody() + ":2222) cannot be reached"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(dir)) << "the run folder was made";
  // Another version of flotilla on the hosts.
  const fs::path other = lab_->dir() / "other";
  fs::create_directories(other);
  std::ofstream(other / "flotilla") << "#!/bin/sh\necho flotilla 0.0.9\n";
  fs::permissions(other / "flotilla", fs::perms::owner_all);
  o = RunIn(lab_->WriteHosts("other.textproto", other.string()), dir, 14);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("host b (root@" + lab_->address(1) + ":2222) has flotilla 0.0.9, the launcher flotilla 0.1.0"),
            std::string::npos)
      << o.output;
  EXPECT_FALSE(fs::exists(dir));
  // flotilla there, but not its world: the world's host says so, and the
  // swarm never runs.
  const fs::path bare = lab_->dir() / "bare";
  fs::create_directories(bare);
  fs::copy_file(kBin, bare / "flotilla", fs::copy_options::overwrite_existing);
  o = RunIn(lab_->WriteHosts("bare.textproto", bare.string(), "b"), dir, 14);
  EXPECT_EQ(o.code, 4) << o.output;
  EXPECT_NE(o.output.find("the session with the world's host b was lost (flotilla host: " + (bare / "flotilla-world").string() +
                          " is missing on this host)"),
            std::string::npos)
      << o.output;
  fs::remove_all(dir);
  // A bad hosts file: named at its line.
  std::ofstream(lab_->dir() / "typo.textproto") << "host { name: \"a\" address: \"" << lab_->address(0)
                                                 << "\" local {} }\nhost { name: \"b\" adress: \"x\" }\n";
  o = RunIn(lab_->dir() / "typo.textproto", dir, 14);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find((lab_->dir() / "typo.textproto").string() + ":2:"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(dir));
  // The launcher must be one of the hosts.
  std::string text = ReadText(lab_->WriteHosts("nolocal.textproto", kInstall, "b"));
  text.replace(text.find("local {}"), 8, "ssh { port: 2222 }");
  std::ofstream(lab_->dir() / "nolocal.textproto") << text;
  o = RunIn(lab_->dir() / "nolocal.textproto", dir, 14);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("no host is the launcher's own"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(dir));
  ExpectEveryHostEmpty();
}

}  // namespace
}  // namespace flotilla::swarm_testing
