// The session between the launcher and a host's supervisor: the wire
// format read in any pieces and refused when broken, and `flotilla host`
// as a process on pipes (what ssh gives it): its agents started, stopped
// when its input closes, their files sent back, its folder removed.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <thread>

#include "deploy/launch/host_stream.h"
#include "deploy/launch/process_group.h"
#include "deploy/io/run_plan.h"
#include "deploy/launch/version.h"
#include "tests/deploy/flotilla_process.h"
#include "tests/deploy/host_stream_testing.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;
using testing::Source;

TEST(HostStreamTest, WhatAHostSaysIsReadInAnyPieces) {
  const std::string log(70000, 'x');
  const std::string bytes = StartedLine("agent-3", 41) + EndedLine("agent-3", 0, 0) + FileFrame("agent-3.log", log) +
                            FileFrame("agent-3.json", "") + EndedLine("agent-4", -1, 9) + kDoneLine;
  for (size_t piece : {size_t{1}, size_t{7}, size_t{4096}, bytes.size()}) {
    HostStreamReader r("b");
    const std::vector<HostEvent> e = FeedInPieces(r, bytes, piece);
    ASSERT_EQ(e.size(), 6u) << piece;
    EXPECT_EQ(e[0].kind, HostEvent::Kind::kStarted);
    EXPECT_EQ(e[0].pid, 41);
    EXPECT_EQ(e[1].kind, HostEvent::Kind::kEnded);
    EXPECT_EQ(e[2].kind, HostEvent::Kind::kFile);
    EXPECT_EQ(e[2].name, "agent-3.log");
    EXPECT_EQ(e[2].content, log);
    EXPECT_EQ(e[3].content, "");
    EXPECT_EQ(e[4].signal, 9);
    EXPECT_EQ(e[5].kind, HostEvent::Kind::kDone);
  }
}

TEST(HostStreamTest, ABrokenStreamIsRefusedAndNamesTheHost) {
  for (const std::string& bad : {std::string("file ../../etc/passwd 4\nroot"), std::string("file a/b 1\nx"),
                                 std::string("ended agent-1 0\n"), std::string("started agent-1 -5\n"),
                                 std::string("hello there\n"), std::string("file x 999999999999\n"),
                                 std::string(5000, 'y')}) {
    HostStreamReader r("board-1");
    auto e = r.Feed(bad.data(), bad.size());
    ASSERT_FALSE(e.ok()) << bad.substr(0, 40);
    EXPECT_NE(e.status().message().find("host board-1"), std::string::npos) << e.status().message();
    // Once broken, it stays broken.
    EXPECT_FALSE(r.Feed("done\n", 5).ok());
  }
  EXPECT_TRUE(SafeRelativePath("security/agent-3.key.pem"));
  for (const char* p : {"", "/etc/x", "a//b", "../x", "a/./b", "-rf", "a b", "a/"}) EXPECT_FALSE(SafeRelativePath(p)) << p;
}

// `flotilla host` on pipes, as ssh runs it: `input` on its stdin (then
// closed after `hold_s`), what it says on stdout.
struct HostRun {
  int code = -1;
  std::string said, log;
};

HostRun RunHostProcess(const std::string& input, const fs::path& work, double hold_s,
                       const std::function<bool(const std::string&)>& until = nullptr) {
  HostRun r;
  ProcessGroup g;
  ProcessGroup::Pipes pipes;
  const fs::path log = work / "host.log";
  auto c = g.SpawnPiped("host", {FLOTILLA_BIN, "--log-level", "info", "host", "--work-dir", work.string()}, log.string(), pipes);
  EXPECT_TRUE(c.ok());
  if (!c.ok()) return r;
  (void)!write(pipes.to_child, input.data(), input.size());
  // What it says until `until` holds (or hold_s passes), then its input closes.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(hold_s);
  fcntl(pipes.from_child, F_SETFL, O_NONBLOCK);
  char buf[65536];
  auto drain = [&] {
    for (ssize_t n; (n = read(pipes.from_child, buf, sizeof buf)) > 0;) r.said.append(buf, n);
  };
  while (std::chrono::steady_clock::now() < deadline && !(until && until(r.said))) {
    drain();
    g.Reap();
    if (g.running() == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  close(pipes.to_child);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (g.running() > 0 && std::chrono::steady_clock::now() < end) {
    drain();
    g.Reap();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  drain();
  close(pipes.from_child);
  r.code = g.children()[0].exit_code;
  r.log = testing::Slurp(log.string());
  return r;
}

pb::HostLaunch TwoAgents() {
  SimOverrides ov;
  ov.domain_id = 56;
  auto setup = LoadSimSetup(Source("deploy/scenarios/swarm_chain.textproto"), ov);
  EXPECT_TRUE(setup.ok()) << setup.status();
  pb::HostLaunch l;
  l.set_version(kFlotillaVersion);
  l.set_host("b");
  *l.mutable_plan() = MakeRunPlan(*setup, 4242, 56, "/launcher/only");
  l.set_first_process(3);
  l.set_processes(2);
  l.set_dds_config(testing::Slurp(fs::path(FLOTILLA_BIN).parent_path() / "cyclonedds.xml"));
  pb::HostFile* f = l.add_file();
  f->set_path("security/secret.pem");
  f->set_content("key");
  f->set_secret(true);
  return l;
}

TEST(HostCommandTest, ItsAgentsStopWhenItsInputClosesAndTheirFilesComeBack) {
  const fs::path work = fs::path(testing::TempDir()) / "host-work";
  fs::create_directories(work);
  const HostRun r = RunHostProcess(LaunchFrame(TwoAgents()), work, 30, [](const std::string& said) {
    return said.find("started agent-3 ") != std::string::npos && said.find("started agent-4 ") != std::string::npos;
  });
  EXPECT_EQ(r.code, 0) << r.log;
  HostStreamReader reader("b");
  auto events = reader.Feed(r.said.data(), r.said.size());
  ASSERT_TRUE(events.ok()) << events.status();
  std::set<std::string> ended, files;
  bool done = false;
  for (const HostEvent& e : *events) {
    if (e.kind == HostEvent::Kind::kEnded) ended.insert(e.name);
    if (e.kind == HostEvent::Kind::kFile) files.insert(e.name);
    done |= e.kind == HostEvent::Kind::kDone;
  }
  EXPECT_EQ(ended, (std::set<std::string>{"agent-3", "agent-4"}));
  EXPECT_TRUE(files.count("agent-3.log") && files.count("agent-4.log")) << r.said.substr(0, 400);
  EXPECT_TRUE(done);
  // Its folder is gone; only the log the test gave it is left.
  for (const auto& e : fs::directory_iterator(work)) EXPECT_EQ(e.path().filename(), "host.log") << e.path();
}

// The world's host: the world first (here with no agent beside it), its
// end said as an agent's, never started again, and its files sent back.
TEST(HostCommandTest, TheWorldsHostStartsTheWorldAndSendsItsFilesBack) {
  const fs::path work = fs::path(testing::TempDir()) / "host-world";
  fs::create_directories(work);
  pb::HostLaunch launch = TwoAgents();
  launch.set_processes(0);
  launch.set_world(true);
  launch.set_world_dds_config(launch.dds_config());
  // Input closed once the world is up (its log says so; a world stopped
  // before it handles signals leaves nothing but its log).
  auto up = [&work](const std::string& said) {
    if (said.find("started world ") == std::string::npos) return false;
    for (const auto& e : fs::directory_iterator(work)) {
      if (e.is_directory() && testing::Slurp((e.path() / "world.log").string()).find(" robots in ") != std::string::npos) {
        return true;
      }
    }
    return false;
  };
  const HostRun r = RunHostProcess(LaunchFrame(launch), work, 30, up);
  EXPECT_EQ(r.code, 0) << r.log;
  HostStreamReader reader("b");
  auto events = reader.Feed(r.said.data(), r.said.size());
  ASSERT_TRUE(events.ok()) << events.status();
  std::multiset<std::string> started, ended;
  std::set<std::string> files;
  for (const HostEvent& e : *events) {
    if (e.kind == HostEvent::Kind::kStarted) started.insert(e.name);
    if (e.kind == HostEvent::Kind::kEnded) ended.insert(e.name);
    if (e.kind == HostEvent::Kind::kFile) files.insert(e.name);
  }
  EXPECT_EQ(started, (std::multiset<std::string>{"world"}));
  EXPECT_EQ(ended, (std::multiset<std::string>{"world"}));
  // Stopped while it waited for its robots: it still wrote its report.
  EXPECT_EQ(files, (std::set<std::string>{"history.pb", "world.json", "world.log"})) << r.said.substr(0, 400);
  for (const auto& e : fs::directory_iterator(work)) EXPECT_EQ(e.path().filename(), "host.log") << e.path();
}

// The monitor's host: the monitor first, its dashboard's URL said as soon
// as it listens, its log and recording sent back.
TEST(HostCommandTest, TheMonitorsHostSaysTheDashboardsUrlAndSendsTheRecordingBack) {
  const fs::path work = fs::path(testing::TempDir()) / "host-monitor";
  fs::create_directories(work);
  pb::HostLaunch launch = TwoAgents();
  launch.set_processes(0);
  pb::MonitorLaunch* m = launch.mutable_monitor();
  m->set_web(true);
  m->set_port(0);
  m->set_record(true);
  for (int k = 1; k <= 3; ++k) {
    pb::HostFile* f = launch.add_file();
    f->set_path("dds-observer-" + std::to_string(k) + ".xml");
    f->set_content(launch.dds_config());
  }
  const HostRun r = RunHostProcess(LaunchFrame(launch), work, 30, [](const std::string& said) {
    return said.find("file monitor.url ") != std::string::npos;
  });
  EXPECT_EQ(r.code, 0) << r.log;
  HostStreamReader reader("b");
  auto events = reader.Feed(r.said.data(), r.said.size());
  ASSERT_TRUE(events.ok()) << events.status();
  std::multiset<std::string> started, ended;
  std::map<std::string, std::string> files;
  for (const HostEvent& e : *events) {
    if (e.kind == HostEvent::Kind::kStarted) started.insert(e.name);
    if (e.kind == HostEvent::Kind::kEnded) ended.insert(e.name);
    if (e.kind == HostEvent::Kind::kFile) files[e.name] = e.content;
  }
  EXPECT_EQ(started, (std::multiset<std::string>{"monitor"}));
  EXPECT_EQ(ended, (std::multiset<std::string>{"monitor"}));
  EXPECT_EQ(files["monitor.url"].rfind("http://127.0.0.1:", 0), 0u) << files["monitor.url"];
  EXPECT_TRUE(files.count("monitor.log") && files.count("recording.mcap")) << r.said.substr(0, 400);
  EXPECT_EQ(files["recording.mcap"].rfind("\x89MCAP0\r\n", 0), 0u);  // the format's magic
  for (const auto& e : fs::directory_iterator(work)) EXPECT_EQ(e.path().filename(), "host.log") << e.path();
}

TEST(HostCommandTest, ALaunchOfAnotherVersionOrNoLaunchIsRefused) {
  const fs::path work = fs::path(testing::TempDir()) / "host-refused";
  fs::create_directories(work);
  pb::HostLaunch old = TwoAgents();
  old.set_version("flotilla 0.0.1");
  HostRun r = RunHostProcess(LaunchFrame(old), work, 10);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.log.find("the launcher is flotilla 0.0.1, this host " + std::string(kFlotillaVersion)), std::string::npos)
      << r.log;
  r = RunHostProcess("hello\n", work, 10);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.log.find("started by flotilla run --hosts, over ssh"), std::string::npos) << r.log;
  pb::HostLaunch outside = TwoAgents();
  outside.mutable_file(0)->set_path("../escape");
  r = RunHostProcess(LaunchFrame(outside), work, 10);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.log.find("not a plain relative path"), std::string::npos) << r.log;
  pb::HostLaunch beyond = TwoAgents();
  beyond.set_first_process(23);
  r = RunHostProcess(LaunchFrame(beyond), work, 10);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.log.find("are not the plan's"), std::string::npos) << r.log;
  pb::HostLaunch idle = TwoAgents();  // neither agents nor the world
  idle.set_processes(0);
  r = RunHostProcess(LaunchFrame(idle), work, 10);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.log.find("are not the plan's"), std::string::npos) << r.log;
  for (const auto& e : fs::directory_iterator(work)) EXPECT_EQ(e.path().filename(), "host.log") << e.path();
}

}  // namespace
}  // namespace flotilla::deploy
