// Hostile peers on a running swarm's domain (real processes, a real Cyclone
// DDS domain each): a rogue program joins and publishes forged and
// malformed samples of every topic, and floods; a second run started on the
// same domain by hand. The swarm must keep running, reach its yield and
// write a history that checks, and the rogue samples must show in the
// refused counts.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "deploy/launch/process_group.h"
#include "idl/bus.h"
#include "tests/swarm/real_time_faults.h"

namespace flotilla {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kBin = FLOTILLA_BIN;
const std::string kSrc = FLOTILLA_SOURCE_DIR;
constexpr int kRobots = 24;  // swarm_chain.textproto
constexpr int kConnectors = 4;

fs::path FreshDir(const std::string& name) {
  // The test's own participants on the runs' configuration (loopback).
  setenv("CYCLONEDDS_URI", ("file://" + kSrc + "/deploy/cyclonedds.xml").c_str(), 1);
  const fs::path d = fs::temp_directory_path() / ("flotilla-hostile-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in, nullptr, false);
}

std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream t;
  t << in.rdbuf();
  return t.str();
}

int Shell(const std::string& cmd, std::string* output = nullptr) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  std::string o;
  while (size_t n = fread(buf, 1, sizeof buf, p)) o.append(buf, n);
  const int status = pclose(p);
  if (output) *output = o;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A launched `flotilla run` of the demo chain, its exit code once ended.
struct LaunchedRun {
  deploy::ProcessGroup group;
  fs::path dir;
  int index = -1;

  bool Start(const fs::path& d, int domain, const std::vector<std::string>& extra) {
    dir = d;
    std::vector<std::string> argv = {kBin,  "run", kSrc + "/deploy/scenarios/swarm_chain.textproto", "--out",
                                     dir.string(), "--domain", std::to_string(domain), "--retry", "5",
                                     "--latch-timeout", "300"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto r = group.Spawn("flotilla run", argv, (dir.parent_path() / (dir.filename().string() + ".log")).string());
    if (!r.ok()) return false;
    index = *r;
    return true;
  }
  bool ended() {
    group.Reap();
    return group.children()[index].exited;
  }
  // Waits (bounded) for the launcher to end; its exit code, -1 if it did not.
  int Wait(std::chrono::seconds limit) {
    const auto until = Clock::now() + limit;
    while (!ended() && Clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (!ended()) {
      group.Signal(index, SIGTERM);
      return -1;
    }
    return group.children()[index].exit_code;
  }
  std::string Log() const { return ReadText(dir.parent_path() / (dir.filename().string() + ".log")); }
};

// Keeps a failed test's run folders, with their logs shown.
void Done(const std::vector<fs::path>& dirs) {
  for (const fs::path& dir : dirs) {
    if (!::testing::Test::HasFailure()) {
      fs::remove_all(dir);
      continue;
    }
    for (const char* name : {"launcher.log", "world.log", "agent-0.log", "agent-3.log"}) {
      std::printf("--- %s\n%s", (dir / name).c_str(), ReadText(dir / name).c_str());
    }
    std::printf("run folder kept: %s\n", dir.c_str());
  }
}

// Reads the run id and the world's state off the bus, as a stranger would.
class Spy {
 public:
  explicit Spy(int domain) {
    auto pp = bus::Participant::Create(static_cast<uint32_t>(domain));
    if (!pp.ok()) return;
    pp_.emplace(std::move(pp).value());
    auto s = pp_->Reader(bus::Topic::kWorldStatus, {});
    if (s.ok()) status_ = std::move(s).value();
  }
  // The newest world status, if one came.
  std::optional<flotilla_dds_WorldStatus> Poll() {
    std::optional<flotilla_dds_WorldStatus> last;
    if (!status_) return last;
    bus::TakeAll<flotilla_dds_WorldStatus>(status_.get(), [&](const flotilla_dds_WorldStatus& s,
                                                              const dds_sample_info_t& info) {
      if (info.valid_data) last = s;
    });
    return last;
  }
  // World statuses heard from any participant but `own` (this process's
  // rogues), since the last call.
  int HeardFromOthers(const std::vector<dds_guid_t>& own) {
    if (!status_) return 0;
    if (!senders_) senders_.emplace(status_.get());
    int n = 0;
    bus::TakeAll<flotilla_dds_WorldStatus>(status_.get(), [&](const flotilla_dds_WorldStatus&,
                                                              const dds_sample_info_t& info) {
      const bus::Sender* from = senders_->Of(info.publication_handle);
      bool mine = false;
      for (const dds_guid_t& g : own) mine |= from && bus::SameParticipant(from->participant, g);
      if (info.valid_data && !mine) ++n;
    });
    return n;
  }

 private:
  std::optional<bus::Participant> pp_;
  bus::Entity status_;
  std::optional<bus::Senders> senders_;
};

// One participant of the rogue: a writer of every topic, in every
// partition a run uses, under a claimed identity (or none).
class Rogue {
 public:
  Rogue(int domain, bus::Identity claim, int hosts) {
    auto pp = bus::Participant::Create(static_cast<uint32_t>(domain), {1.0, claim, std::nullopt});
    if (!pp.ok()) return;
    pp_.emplace(std::move(pp).value());
    const std::vector<std::string> none, world = {bus::kWorldPartition};
    std::vector<std::string> all_hosts;
    for (int h = 0; h < hosts; ++h) all_hosts.push_back(bus::HostPartition(h));
    auto make = [&](bus::Topic t, const std::vector<std::string>& parts) {
      auto w = pp_->Writer(t, parts);
      return w.ok() ? std::move(w).value() : bus::Entity();
    };
    status_ = make(bus::Topic::kRobotStatus, none);
    clock_ = make(bus::Topic::kClock, none);
    latch_ = make(bus::Topic::kLatchState, all_hosts);
    request_ = make(bus::Topic::kLatchRequest, world);
    link_world_ = make(bus::Topic::kLink, world);
    link_hosts_ = make(bus::Topic::kLink, all_hosts);
    event_ = make(bus::Topic::kRuleEvent, world);
    pose_ = make(bus::Topic::kPose, none);
    wstatus_ = make(bus::Topic::kWorldStatus, none);
    control_ = make(bus::Topic::kRunControl, none);
    info_ = make(bus::Topic::kRunInfo, none);
    roster_ = make(bus::Topic::kRoster, none);
  }
  bool ok() const { return pp_.has_value() && status_ && roster_; }
  dds_guid_t guid() const { return pp_->guid(); }

  // One round of forged and malformed samples of every topic.
  void Round(uint32_t run_id, std::mt19937_64& rng) {
    auto any = [&](uint64_t n) { return static_cast<uint32_t>(rng() % n); };
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const uint32_t robot = any(kRobots), slot = 1 + any(kConnectors);
    const uint32_t wild[] = {robot, kRobots, 0xFFFFFFFFu, 1u << 30};
    const uint32_t some = wild[any(4)];

    flotilla_dds_RunControl rc{};
    rc.run_id = any(2) ? run_id : run_id + 1;
    rc.command = static_cast<uint8_t>(any(6));
    rc.real_time_factor = any(2) ? 1e-3 : nan;
    rc.seq = rng();
    for (uint8_t& b : rc.mac) b = static_cast<uint8_t>(rng());
    Write(control_, &rc);

    flotilla_dds_Clock k{};
    k.run_id = run_id;
    k.state = static_cast<uint8_t>(any(2) ? uint32_t{bus::kStopped} : any(256));
    k.reason = 3;
    k.real_time_factor = any(2) ? 1e6 : nan;
    k.sim_time_ns = any(2) ? -1 : INT64_MAX / 2;
    Write(clock_, &k);

    flotilla_dds_LatchState ls{};
    ls.robot = any(2) ? robot : some;
    ls.slot = static_cast<uint8_t>(any(2) ? slot : any(256));
    ls.peer = any(2) ? (robot + 1) % kRobots : some;
    ls.peer_slot = static_cast<uint8_t>(slot);
    ls.contact = 1 + any(200);
    ls.state = static_cast<uint8_t>(any(2) ? 3 : any(256));
    Write(latch_, &ls);

    flotilla_dds_LatchRequest q{};
    q.robot = any(2) ? robot : some;
    q.slot = static_cast<uint8_t>(any(2) ? slot : any(256));
    q.contact = 1 + any(200);
    q.keep = any(2) != 0;
    q.reason = static_cast<uint8_t>(any(4));
    Write(request_, &q);

    flotilla_dds_LinkMessage m{};
    m.dst = any(2) ? robot : some;
    m.dst_slot = static_cast<uint8_t>(any(2) ? slot : any(256));
    m.src = any(2) ? (robot + 3) % kRobots : some;
    m.src_slot = static_cast<uint8_t>(slot);
    m.contact = 1 + any(200);
    m.deliver_ns = any(2) ? static_cast<int64_t>(rng() >> 1) : -static_cast<int64_t>(any(1000000));
    m.seq = any(2) ? 1 : rng();
    m.type = static_cast<uint8_t>(any(2) ? any(5) : any(256));
    m.kind = static_cast<uint8_t>(any(4));
    m.txn = rng();
    m.label_a = any(2) ? any(8) : static_cast<uint32_t>(rng());
    m.label_h = static_cast<uint16_t>(any(2) ? any(5) : rng());
    m.rule = any(2) ? any(8) : static_cast<uint32_t>(rng());
    m.reason = static_cast<uint8_t>(any(256));
    Write(any(2) ? link_world_ : link_hosts_, &m);

    flotilla_dds_RuleEvent e{};
    e.robot = any(2) ? robot : some;
    e.txn = rng();
    e.kind = static_cast<uint8_t>(any(6));
    e.rule = any(2) ? any(8) : static_cast<uint32_t>(rng());
    e.slot = static_cast<uint8_t>(any(2) ? slot : any(256));
    e.peer = any(2) ? (robot + 1) % kRobots : some;
    e.before_a = any(8);
    e.after_a = any(2) ? any(8) : static_cast<uint32_t>(rng());
    e.after_n = static_cast<uint16_t>(any(6));
    e.sim_time_ns = any(2) ? -5 : static_cast<int64_t>(rng() >> 1);
    e.seq = rng();
    Write(event_, &e);

    flotilla_dds_RobotStatus s{};
    s.robot_id = any(2) ? robot : some;
    s.label_a = any(2) ? any(8) : static_cast<uint32_t>(rng());
    s.label_n = static_cast<uint8_t>(any(256));
    s.connectors = static_cast<uint16_t>(any(2) ? kConnectors : any(65536));
    s.latched_mask = static_cast<uint8_t>(rng());
    for (uint32_t& p : s.peer) p = any(2) ? any(kRobots) : static_cast<uint32_t>(rng());
    s.seq = rng();
    Write(status_, &s);
    // A dispose of a real robot's instance: as if it had left.
    if (any(4) == 0) dds_dispose(status_.get(), &s);

    flotilla_dds_PoseBlock b{};
    b.first_robot = any(2) ? 0 : some;
    b.count = static_cast<uint16_t>(any(2) ? 32 : any(65536));
    for (int i = 0; i < 32; ++i) b.x_m[i] = any(2) ? nan : 1e300;
    Write(pose_, &b);

    flotilla_dds_WorldStatus w{};
    w.run_id = run_id;
    w.state = bus::kStopped;
    w.reason = 1;  // "target yield reached"
    w.yield = 1000;
    w.robots_expected = kRobots;
    Write(wstatus_, &w);

    const dds_guid_t self = guid();
    flotilla_dds_Roster r{};
    r.run_id = run_id;
    r.first_host = 0;
    r.participants._buffer = const_cast<uint8_t*>(self.v);
    r.participants._length = r.participants._maximum = sizeof self.v;
    r.participants._release = false;
    Write(roster_, &r);
  }

  // Another run's description, and junk for a plan.
  void ForeignRunInfo(uint32_t run_id) {
    uint8_t junk[64];
    for (size_t i = 0; i < sizeof junk; ++i) junk[i] = static_cast<uint8_t>(0xA5 ^ i);
    flotilla_dds_RunInfo info{};
    info.run_id = run_id + 7;
    info.plan._buffer = junk;
    info.plan._length = info.plan._maximum = sizeof junk;
    info.plan._release = false;
    Write(info_, &info);
  }

  // Link messages as fast as the bus takes them, for `seconds`; how many.
  uint64_t Flood(double seconds, std::mt19937_64& rng) {
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    uint64_t n = 0;
    flotilla_dds_LinkMessage m{};
    while (Clock::now() < until && n < 2'000'000) {
      m.dst = static_cast<uint32_t>(n % kRobots);
      m.dst_slot = static_cast<uint8_t>(1 + n % kConnectors);
      m.src = static_cast<uint32_t>((n + 5) % kRobots);
      m.src_slot = 1;
      m.contact = 1 + rng() % 100;
      m.seq = ++n;
      Write(link_hosts_, &m);
    }
    return n;
  }

  // Readers its writers have matched, summed: who would hear it (but its
  // world status, which a Spy of this process reads).
  int Matched() const {
    int n = 0;
    for (const bus::Entity* w : {&status_, &clock_, &latch_, &request_, &link_world_, &link_hosts_, &event_, &pose_,
                                 &control_, &info_, &roster_}) {
      if (*w) n += bus::MatchedReaders(w->get());
    }
    return n;
  }

 private:
  static void Write(const bus::Entity& w, const void* sample) {
    if (w) dds_write(w.get(), sample);
  }
  std::optional<bus::Participant> pp_;
  bus::Entity status_, clock_, latch_, request_, link_world_, link_hosts_, event_, pose_, wstatus_, control_, info_,
      roster_;
};

uint32_t RunIdOf(const fs::path& dir) {
  std::ifstream in(dir / "plan.textproto");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("run_id: ", 0) == 0) return static_cast<uint32_t>(std::stoul(line.substr(8)));
  }
  return 0;
}

// Waits (bounded) until the world reports its clock running.
bool WaitRunning(Spy& spy, LaunchedRun& run, std::chrono::seconds limit) {
  const auto until = Clock::now() + limit;
  while (Clock::now() < until && !run.ended()) {
    if (auto s = spy.Poll(); s && s->state == bus::kRunning) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

uint64_t Sum(const nlohmann::json& counts) {
  uint64_t n = 0;
  if (counts.is_object()) {
    for (const nlohmann::json& v : counts) n += v.get<uint64_t>();
  }
  return n;
}

bool HasKeyStartingWith(const nlohmann::json& counts, const std::string& prefix) {
  if (!counts.is_object()) return false;
  for (const auto& [k, v] : counts.items()) {
    if (k.rfind(prefix, 0) == 0 && v.get<uint64_t>() > 0) return true;
  }
  return false;
}

TEST(HostileTest, ASwarmUnderARogueParticipantAssemblesAndCountsWhatItRefused) {
  constexpr int kDomain = 30;
  const fs::path base = FreshDir("rogue");
  LaunchedRun run;
  // At 100x the rogue is heard for the whole run (tens of seconds); two
  // targets, not four (the last chains of a run take longest, and vary most).
  ASSERT_TRUE(run.Start(base / "run", kDomain, {"--rtf", "100", "--target-yield", "2"}));
  Spy spy(kDomain);
  ASSERT_TRUE(WaitRunning(spy, run, std::chrono::seconds(120))) << run.Log();
  const uint32_t run_id = RunIdOf(run.dir);
  ASSERT_NE(run_id, 0u);

  // Strangers of every kind: no identity; claiming the world; claiming
  // agent process 3; claiming the launcher; and one of another run.
  std::vector<std::unique_ptr<Rogue>> rogues;
  rogues.push_back(std::make_unique<Rogue>(kDomain, bus::Identity{}, kRobots));
  rogues.push_back(std::make_unique<Rogue>(kDomain, bus::Identity{bus::Role::kWorld, run_id, -1}, kRobots));
  rogues.push_back(std::make_unique<Rogue>(kDomain, bus::Identity{bus::Role::kAgent, run_id, 3}, kRobots));
  rogues.push_back(std::make_unique<Rogue>(kDomain, bus::Identity{bus::Role::kLauncher, run_id, -1}, kRobots));
  rogues.push_back(std::make_unique<Rogue>(kDomain, bus::Identity{bus::Role::kAgent, run_id + 1, 0}, kRobots));
  for (const auto& r : rogues) ASSERT_TRUE(r->ok());
  // Heard by the swarm before the forgeries start (a loaded sanitizer build
  // takes seconds to discover five new participants; a quick run could
  // otherwise end before hearing any).
  for (int i = 0; i < 300 && !run.ended(); ++i) {
    bool all = true;
    for (const auto& r : rogues) all &= r->Matched() > 0;
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  rogues[0]->ForeignRunInfo(run_id);

  std::mt19937_64 rng(42);
  uint64_t rounds = 0, flooded = 0;
  const auto until = Clock::now() + std::chrono::seconds(90);
  while (!run.ended() && Clock::now() < until && rounds < 20000) {
    for (int i = 0; i < 50 && !run.ended(); ++i, ++rounds) {
      for (const auto& r : rogues) r->Round(run_id, rng);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    // Bursts at full rate, a fifth of the time: the sanitizer build's swarm
    // must still get through its run on 2 cores.
    if (!run.ended()) flooded += rogues[rounds % rogues.size()]->Flood(0.1, rng);
  }
  const int code = run.Wait(std::chrono::seconds(120));
  EXPECT_GT(rounds, 10u);
  EXPECT_GT(flooded, 100u);

  // The run went on to its yield, its history checks, nothing is left.
  EXPECT_EQ(code, 0) << run.Log();
  const nlohmann::json w = ReadJson(run.dir / "world.json");
  ASSERT_TRUE(w.is_object());
  EXPECT_EQ(w["end"], "target_yield");
  EXPECT_EQ(w["final_yield"], 2);
  swarm_testing::ExpectWrongStructuresOnlyFromStaleFirings(w["faults"]);
  EXPECT_TRUE(w["dead_robots"].empty()) << w["dead_robots"].dump();
  std::string out;
  EXPECT_EQ(Shell(kBin + " check --max-disagreement 120 " + (run.dir / "history.pb").string(), &out), 0) << out;
  // The recording holds the run, not the rogue (the monitor believes the
  // world and the roster's processes only): its rule events check too.
  EXPECT_EQ(Shell(kBin + " check --max-disagreement 120 " + (run.dir / "recording.mcap").string(), &out), 0) << out;

  // What each refused, by kind.
  const nlohmann::json s = ReadJson(run.dir / "summary.json");
  ASSERT_TRUE(s.is_object());
  const nlohmann::json& world = s["rejected"]["world"];
  const nlohmann::json& agents = s["rejected"]["agents"];
  for (const char* kind : {"run control: ", "latch request: ", "rule event: ", "robot status: ", "link (relay): ",
                           "run info: "}) {
    EXPECT_TRUE(HasKeyStartingWith(world, kind)) << kind << " in " << world.dump();
  }
  for (const char* kind : {"clock: ", "latch state: ", "link: ", "roster: "}) {
    EXPECT_TRUE(HasKeyStartingWith(agents, kind)) << kind << " in " << agents.dump();
  }
  EXPECT_GT(Sum(agents), 1000u) << agents.dump();  // a flood is refused, not queued (writers overwrite what readers miss)
  std::printf("rogue: %llu rounds, %llu flooded; refused by the world %llu, by the agents %llu\n",
              static_cast<unsigned long long>(rounds), static_cast<unsigned long long>(flooded),
              static_cast<unsigned long long>(Sum(world)), static_cast<unsigned long long>(Sum(agents)));
  Done({run.dir});
  if (!::testing::Test::HasFailure()) fs::remove_all(base);
}

// With DDS Security (`--secure`) the same strangers are not refused: they
// are never heard. Nothing of theirs reaches a process of the run (no
// refused sample anywhere), none of their writers is matched, and a
// stranger's reader hears nothing of the run, from before its start to its
// end; the run assembles and its history and recording check.
TEST(HostileTest, ASecureSwarmHearsNoStrangerAndAStrangerHearsNothing) {
  constexpr int kDomain = 7;
  const fs::path base = FreshDir("secure");
  LaunchedRun run;
  // DDS Security's handshakes (two per pair of the 25 processes) take a
  // while under the sanitizers on a busy host: a longer wait for them.
  ASSERT_TRUE(run.Start(base / "run", kDomain,
                        {"--rtf", "200", "--target-yield", "2", "--secure", "--discovery-timeout", "240"}));
  uint32_t run_id = 0;
  for (int i = 0; i < 600 && run_id == 0 && !run.ended(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    run_id = RunIdOf(run.dir);
  }
  ASSERT_NE(run_id, 0u) << run.Log();
  Spy spy(kDomain);
  std::vector<std::unique_ptr<Rogue>> rogues;
  rogues.push_back(std::make_unique<Rogue>(kDomain, bus::Identity{}, kRobots));
  rogues.push_back(std::make_unique<Rogue>(kDomain, bus::Identity{bus::Role::kWorld, run_id, -1}, kRobots));
  rogues.push_back(std::make_unique<Rogue>(kDomain, bus::Identity{bus::Role::kAgent, run_id, 3}, kRobots));
  for (const auto& r : rogues) ASSERT_TRUE(r->ok());
  std::vector<dds_guid_t> own;
  for (const auto& r : rogues) own.push_back(r->guid());

  std::mt19937_64 rng(43);
  uint64_t rounds = 0, heard = 0;
  int matched = 0;
  const auto until = Clock::now() + std::chrono::seconds(300);
  while (!run.ended() && Clock::now() < until && rounds < 40000) {
    for (int i = 0; i < 50 && !run.ended(); ++i, ++rounds) {
      for (const auto& r : rogues) r->Round(run_id, rng);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    for (const auto& r : rogues) matched = std::max(matched, r->Matched());
    heard += static_cast<uint64_t>(spy.HeardFromOthers(own));
  }
  const int code = run.Wait(std::chrono::seconds(120));
  EXPECT_GT(rounds, 10u);
  EXPECT_EQ(matched, 0) << "a stranger's writer was matched by a reader of the run";
  EXPECT_EQ(heard, 0u) << "a stranger heard the world's status";

  EXPECT_EQ(code, 0) << run.Log();
  const nlohmann::json w = ReadJson(run.dir / "world.json");
  ASSERT_TRUE(w.is_object());
  EXPECT_EQ(w["end"], "target_yield");
  EXPECT_EQ(w["final_yield"], 2);
  swarm_testing::ExpectWrongStructuresOnlyFromStaleFirings(w["faults"]);
  std::string out;
  EXPECT_EQ(Shell(kBin + " check --max-disagreement 120 " + (run.dir / "history.pb").string(), &out), 0) << out;
  EXPECT_EQ(Shell(kBin + " check --max-disagreement 120 " + (run.dir / "recording.mcap").string(), &out), 0) << out;
  const nlohmann::json s = ReadJson(run.dir / "summary.json");
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(Sum(s["rejected"]["world"]), 0u) << s["rejected"].dump();
  EXPECT_EQ(Sum(s["rejected"]["agents"]), 0u) << s["rejected"].dump();
  std::printf("secure: %llu rounds of forgeries by 3 strangers, none heard\n", static_cast<unsigned long long>(rounds));
  Done({run.dir});
  if (!::testing::Test::HasFailure()) fs::remove_all(base);
}

TEST(HostileTest, ASecondRunOnTheSameDomainRefusesToStartAndTheFirstGoesOn) {
  constexpr int kDomain = 31;
  const fs::path base = FreshDir("two-runs");
  LaunchedRun first, second;
  // The first runs slowly enough (20x) to be there for the whole test, and
  // is stopped at its end (SIGTERM, as Ctrl-C): what matters is that it went
  // on undisturbed while the second came and went.
  ASSERT_TRUE(first.Start(base / "first", kDomain, {"--rtf", "20"}));
  Spy spy(kDomain);
  ASSERT_TRUE(WaitRunning(spy, first, std::chrono::seconds(120))) << first.Log();
  ASSERT_TRUE(second.Start(base / "second", kDomain, {"--rtf", "200"}));
  const int second_code = second.Wait(std::chrono::seconds(120));
  EXPECT_FALSE(first.ended()) << first.Log();
  std::this_thread::sleep_for(std::chrono::seconds(2));  // still running, and running on
  const auto running = spy.Poll();
  EXPECT_TRUE(running && running->state == bus::kRunning);
  first.group.Signal(first.index, SIGTERM);
  const int first_code = first.Wait(std::chrono::seconds(60));

  EXPECT_EQ(second_code, 4) << second.Log();
  const std::string said = second.Log() + ReadText(second.dir / "world.log");
  EXPECT_NE(said.find("another run"), std::string::npos) << said;
  // Said as what it is, and nothing of a run that never was.
  EXPECT_NE(second.Log().find("the world refused to start (exit 4): DDS domain"), std::string::npos) << second.Log();
  EXPECT_NE(second.Log().find("is in use by another run"), std::string::npos) << second.Log();
  EXPECT_EQ(second.Log().find("discovered in"), std::string::npos) << second.Log();
  EXPECT_EQ(second.Log().find("encounters 0"), std::string::npos) << second.Log();
  const nlohmann::json w2 = ReadJson(second.dir / "world.json");
  ASSERT_TRUE(w2.is_object());
  EXPECT_EQ(w2["end"], "conflict");

  EXPECT_EQ(first_code, 3) << first.Log();  // stopped by the test
  const nlohmann::json w1 = ReadJson(first.dir / "world.json");
  ASSERT_TRUE(w1.is_object());
  EXPECT_EQ(w1["end"], "stopped");
  swarm_testing::ExpectWrongStructuresOnlyFromStaleFirings(w1["faults"]);
  // It heard the second run's robots, and used none of their samples.
  EXPECT_TRUE(HasKeyStartingWith(w1["rejected"], "robot status: ")) << w1["rejected"].dump();
  std::string out;
  EXPECT_EQ(Shell(kBin + " check --max-disagreement 120 " + (first.dir / "history.pb").string(), &out), 0) << out;
  Done({first.dir, second.dir});
  if (!::testing::Test::HasFailure()) fs::remove_all(base);
}

}  // namespace
}  // namespace flotilla
