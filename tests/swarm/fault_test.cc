// The fault matrix (docs/reliability.md), each case with
// "nothing lost" as its check: the history checks, the remaining robots
// reach the yield they allow, no process is left behind, and the exit code
// and message say what happened. Real processes on a real Cyclone domain
// each (tests/README.md); the single killed and stopped agents and the
// killed world are in swarm_test.cc, a second run on a running one's
// domain in hostile_test.cc.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "tests/swarm/swarm_harness.h"

namespace flotilla {
namespace {

using namespace swarm_testing;

// Robots of the demo chain (swarm_chain.textproto) and its target's size.
constexpr int kRobots = 24, kTargetSize = 6;
// The runs that must reach a yield after a fault are smaller, so that the
// test's bound holds under the sanitizers too: to build every chain the
// robots allow takes 24 robots a mean of 10,400 s simulated (sd 11,700 s;
// flotilla sim --level agents --modules 24 --retry 5 --latch-timeout 300),
// 12 robots 1,550 s (sd 2,300 s), 8 robots 1,440 s (sd 2,360 s: two
// pieces of 4 wait for an unlink), 10 robots 220 s (sd 190 s).
constexpr int kTwoChains = 12;   // every robot needed
constexpr int kFifteen = 15;     // a third killed: 10 living, one chain and 4 to spare

// Orphans (processes whose launcher was killed) are reparented to this
// process and reaped here, so that "gone" means gone, not a zombie.
void BecomeSubreaper() { prctl(PR_SET_CHILD_SUBREAPER, 1); }
void ReapOrphans() {
  while (waitpid(-1, nullptr, WNOHANG) > 0) {
  }
}

// Waits (bounded) until none of the run's processes is there.
bool AllGone(const fs::path& dir, std::chrono::seconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    ReapOrphans();
    bool any = false;
    for (const auto& [name, pid] : Pids(dir)) any |= kill(pid, 0) == 0;
    if (!any) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

// A third of the agents killed at once (SIGKILL) soon after the clock
// starts: the world gives each up, releases its latches, lowers the target
// to what the 10 living robots allow, and the run reaches it and says so.
TEST(FaultTest, AThirdOfTheAgentsKilledLeaveTheRestToReachWhatTheyAllow) {
  const fs::path dir = FreshDir("kill-third");
  deploy::ProcessGroup launcher;
  // The locked protocol: the test is about the deaths, and under the plain
  // one a stale firing now and then builds a wrong structure of 7 that
  // leaves the 10 living robots no chain to build.
  ASSERT_TRUE(Launch(launcher, dir, 8,
                     {"--modules", std::to_string(kFifteen), "--rtf", "200", "--retry", "5", "--latch-timeout", "300",
                      "--protocol", "locked"}));
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "world.log");
  const auto pids = Pids(dir);
  std::vector<int> victims;
  for (int h = 0; h < kFifteen; h += 3) {  // every third robot's process: 0, 3, ..., 12
    ASSERT_TRUE(pids.count("agent-" + std::to_string(h)));
    ASSERT_EQ(kill(pids.at("agent-" + std::to_string(h)), SIGKILL), 0);
    victims.push_back(h);
  }
  ASSERT_TRUE(launcher.WaitAll(300)) << "the run did not end";
  const std::string said = ReadText(dir / "launcher.log");
  EXPECT_EQ(launcher.children()[0].exit_code, 6) << said;
  EXPECT_NE(said.find("a lowered target yield reached (robots were lost)"), std::string::npos) << said;
  const nlohmann::json w = ReadJson(dir / "world.json");
  std::vector<int> dead = w["dead_robots"].get<std::vector<int>>();
  std::sort(dead.begin(), dead.end());
  EXPECT_EQ(dead, victims);
  const int allowed = (kFifteen - static_cast<int>(victims.size())) / kTargetSize;
  EXPECT_EQ(w["target_lowered"], true);
  EXPECT_EQ(w["target_yield"], allowed);
  EXPECT_EQ(w["final_yield"], allowed);
  EXPECT_EQ(w["faults"]["wrong_structures"], 0);
  EXPECT_EQ(w["faults"]["stale_firings"], 0);
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  EXPECT_EQ(ReadJson(dir / "summary.json")["ended_early"].size(), victims.size());
  ExpectNoneLeft(dir);
  Done(dir);
}

// swarm.restart "fresh": three agents killed (SIGKILL) soon after the clock
// starts are started again once the world has given their robots up; the
// world takes the new processes, their robots come back with their initial
// labels, the target is not lowered, and the whole target is reached.
TEST(FaultTest, KilledAgentsStartedAgainBringTheirRobotsBackFresh) {
  const fs::path dir = FreshDir("restart");
  deploy::ProcessGroup launcher;
  ASSERT_TRUE(Launch(launcher, dir, 57,
                     {"--modules", std::to_string(kTwoChains), "--rtf", "200", "--retry", "5", "--latch-timeout", "300",
                      "--restart", "fresh"}));
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "world.log");
  const auto pids = Pids(dir);
  const std::vector<int> victims = {1, 5, 10};
  for (int h : victims) {
    ASSERT_TRUE(pids.count("agent-" + std::to_string(h)));
    ASSERT_EQ(kill(pids.at("agent-" + std::to_string(h)), SIGKILL), 0);
  }
  ASSERT_TRUE(launcher.WaitAll(300)) << "the run did not end";
  const std::string said = ReadText(dir / "launcher.log");
  EXPECT_EQ(launcher.children()[0].exit_code, 0) << said;
  EXPECT_NE(said.find("agent processes started again (their robots fresh): 3"), std::string::npos) << said;
  const nlohmann::json w = ReadJson(dir / "world.json");
  EXPECT_EQ(w["restarted_processes"], 3) << w.dump();
  std::vector<int> dead = w["dead_robots"].get<std::vector<int>>(), back = w["revived_robots"].get<std::vector<int>>();
  std::sort(dead.begin(), dead.end());
  std::sort(back.begin(), back.end());
  EXPECT_EQ(dead, victims);
  EXPECT_EQ(back, victims);
  EXPECT_EQ(w["target_lowered"], false);
  EXPECT_EQ(w["final_yield"], kTwoChains / kTargetSize);  // every robot in a chain, the started again too
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  // The recording has the deaths and the fresh starts too (rule events of
  // kinds 5 and 6): the history rebuilt from it checks as the world's.
  const Outcome recorded = Shell(kBin + " check --max-disagreement 120 " + (dir / "recording.mcap").string());
  EXPECT_EQ(recorded.code, 0) << recorded.output;
  // Each victim twice in the summary: the killed process and the one started again.
  std::map<std::string, int> seen;
  const nlohmann::json sum = ReadJson(dir / "summary.json");
  for (const auto& p : sum["processes"]) ++seen[p["name"].get<std::string>()];
  for (int h : victims) EXPECT_EQ(seen["agent-" + std::to_string(h)], 2) << h;
  ExpectNoneLeft(dir);
  Done(dir);
}

// The launcher killed (SIGKILL) mid-run: every process it started dies
// with it (PR_SET_PDEATHSIG), its domain's lease is free again, and the
// recording (cut where the monitor died) is read back and checks.
TEST(FaultTest, ALauncherKilledTakesEveryProcessWithItAndTheRecordingChecks) {
  BecomeSubreaper();
  const fs::path dir = FreshDir("kill-launcher");
  deploy::ProcessGroup launcher;
  // A leased domain (none given), to see the lease freed.
  fs::create_directories(dir);
  ASSERT_TRUE(launcher
                  .Spawn("flotilla run",
                         {kBin, "run", kSrc + "/deploy/scenarios/swarm_chain.textproto", "--out", dir.string(), "--rtf",
                          "100", "--retry", "5", "--latch-timeout", "300"},
                         (dir / "launcher.log").string())
                  .ok());
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "world.log");
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const auto pids = Pids(dir);
  ASSERT_GE(pids.size(), static_cast<size_t>(kRobots + 1));
  launcher.Signal(0, SIGKILL);
  launcher.WaitAll(10);
  EXPECT_TRUE(AllGone(dir, std::chrono::seconds(15))) << "processes of the killed launcher are still there";

  // The plan names the leased domain; its lock is free for the next run.
  const std::string plan = ReadText(dir / "plan.textproto");
  const size_t at = plan.find("domain_id: ");
  ASSERT_NE(at, std::string::npos);
  const int domain = std::stoi(plan.substr(at + 11));
  const char* tmp = std::getenv("TMPDIR");
  const fs::path lock = fs::path(tmp && *tmp ? tmp : "/tmp") / "flotilla-domains" / (std::to_string(domain) + ".lock");
  const Outcome locked = Shell("flock -n " + lock.string() + " true");
  EXPECT_EQ(locked.code, 0) << "domain " << domain << "'s lease is still held: " << locked.output;

  // The recording holds the run up to the monitor's death, and checks.
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "recording.mcap").string());
  EXPECT_EQ(check.code, 0) << check.output;
  EXPECT_NE(check.output.find("every one a valid step"), std::string::npos) << check.output;
  EXPECT_FALSE(fs::exists(dir / "summary.json"));  // the launcher wrote none: it never came to it
  Done(dir);
}

// The run folder's disk fills while the run writes (a 160 KiB tmpfs, in a
// mount namespace of its own): the recording stops with what it had, the
// reports that do not fit are left out whole (never half-written), and
// the launcher says so and exits 7.
TEST(FaultTest, AFullDiskLeavesOnlyWholeFilesAndExitsSeven) {
  const fs::path dir = FreshDir("full-disk");
  const fs::path mnt = dir / "mnt", out = dir / "out";
  fs::create_directories(mnt);
  fs::create_directories(out);
  const Outcome probe =
      Shell("unshare -m --propagation private sh -c 'mount -t tmpfs -o size=64k none " + mnt.string() + "'");
  if (probe.code != 0) GTEST_SKIP() << "cannot make a small tmpfs here (unshare -m and mount): " << probe.output;
  // Inside the namespace: the run, then what it left copied out (the
  // tmpfs goes with the namespace).
  {
    std::ofstream script(dir / "full.sh");
    script << "mount -t tmpfs -o size=160k none '" << mnt.string() << "' || exit 1\n"
           << "'" << kBin << "' run '" << kSrc << "/deploy/scenarios/swarm_chain.textproto' --out '"
           << (mnt / "run").string() << "' --domain 10 --rtf 400 --target-yield 2 --retry 5 --latch-timeout 300 > '"
           << (out / "said.txt").string() << "' 2>&1\n"
           << "echo $? > '" << (out / "code").string() << "'\n"
           << "cp -r '" << (mnt / "run").string() << "' '" << (out / "run").string() << "'\n";
  }
  const Outcome o = Shell("timeout 300 unshare -m --propagation private sh " + (dir / "full.sh").string());
  ASSERT_EQ(o.code, 0) << o.output;
  const std::string said = ReadText(out / "said.txt");
  EXPECT_EQ(std::stoi(ReadText(out / "code")), 7) << said;
  EXPECT_NE(said.find("No space left on device"), std::string::npos) << said;
  EXPECT_NE(said.find("not written"), std::string::npos) << said;
  // Whatever is there is whole: no temporary files, every JSON parses.
  for (const auto& e : fs::directory_iterator(out / "run")) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp."), std::string::npos) << name << " was left half-written";
    if (e.path().extension() == ".json") {
      std::ifstream in(e.path());
      EXPECT_FALSE(nlohmann::json::parse(in, nullptr, false).is_discarded()) << name;
    }
  }
  // The recording keeps what it wrote before the disk filled.
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (out / "run" / "recording.mcap").string());
  EXPECT_EQ(check.code, 0) << check.output;
  Done(dir);
}

// A program holds the domain's discovery port: the run refuses before it
// starts anything, names the port, and exits 4 (the swarm never ran).
TEST(FaultTest, ATakenDdsPortIsNamedBeforeAnythingStarts) {
  const fs::path dir = FreshDir("port");
  constexpr int kDomain = 11;
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<uint16_t>(7400 + 250 * kDomain));
  sa.sin_addr.s_addr = htonl(INADDR_ANY);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa), 0) << std::strerror(errno);
  const Outcome o = swarm_testing::Run("deploy/scenarios/swarm_chain.textproto", dir, kDomain);
  close(fd);
  EXPECT_EQ(o.code, 4) << o.output;
  EXPECT_NE(o.output.find("discovery port, UDP 10150, is taken by another program"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(dir / "processes.txt")) << "processes were started";
  Done(dir);
}

// Two runs started at the same moment on one domain by hand: each hears
// the other before its clock starts, and a run never goes on beside
// another (exit 4, "another run"); a run that did start (it started first)
// ends as it should, with a history that checks.
TEST(FaultTest, TwoRunsStartedAtOnceOnOneDomainNeverRunTogether) {
  const fs::path base = FreshDir("two-at-once");
  constexpr int kDomain = 12;
  deploy::ProcessGroup runs;
  const std::vector<fs::path> dirs = {base / "a", base / "b"};
  for (const fs::path& d : dirs) {
    fs::create_directories(d);
    ASSERT_TRUE(runs.Spawn("flotilla run",
                           {kBin, "run", kSrc + "/deploy/scenarios/swarm_chain.textproto", "--out", d.string(),
                            "--domain", std::to_string(kDomain), "--rtf", "400", "--target-yield", "2", "--retry",
                            "5", "--latch-timeout", "300"},
                           (d / "launcher.log").string())
                    .ok());
  }
  ASSERT_TRUE(runs.WaitAll(300)) << "the runs did not end";
  int refused = 0, ran = 0;
  for (size_t i = 0; i < dirs.size(); ++i) {
    const int code = runs.children()[i].exit_code;
    const std::string said = ReadText(dirs[i] / "launcher.log");
    if (code == 4) {
      ++refused;
      EXPECT_NE(said.find("another run"), std::string::npos) << said;
    } else {
      ++ran;
      EXPECT_EQ(code, 0) << said;
      const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dirs[i] / "history.pb").string());
      EXPECT_EQ(check.code, 0) << check.output;
    }
    ExpectNoneLeft(dirs[i]);
  }
  EXPECT_GE(refused, 1) << "two runs went on together on one domain";
  std::printf("two runs at once: %d refused, %d ran\n", refused, ran);
  for (const fs::path& d : dirs) Done(d);
  if (!::testing::Test::HasFailure()) fs::remove_all(base);
}

}  // namespace
}  // namespace flotilla
