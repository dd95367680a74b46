// Interventions on a running swarm of processes (docs/interventions.md): a
// schedule's link change and kill happen at their exact simulated times in
// virtual time, two runs of one seed and one schedule give one history, and
// every hop the recording holds took the link then in force; in real time a
// killed process comes back fresh under --restart fresh.
#include <gtest/gtest.h>

#include "deploy/io/history_io.h"
#include "deploy/report/recording_history_io.h"
#include "flotilla.pb.h"
#include "monitor/mcap_reader.h"
#include "monitor/recorder.h"
#include "tests/swarm/swarm_harness.h"

namespace flotilla::swarm_testing {
namespace {

constexpr int kDomain = 2;
constexpr int64_t kStepNs = 100'000'000'000;  // the link change, at 100 s
constexpr int kKilled = 5;                    // at 150 s

fs::path WriteSchedule(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path p = dir / "schedule.textproto";
  std::ofstream(p) << "intervention { at_s: 100 robots: \"0-3\" link { delay: \"const:3\" } }\n"
                   << "intervention { at_s: 150 robots: \"" << kKilled << "\" kill: true }\n";
  return p;
}

// Every link message of a recording: (sent at, from, to, its delay).
struct Hop {
  int64_t sent_ns, delay_ns;
  uint32_t src, dst;
};
std::vector<Hop> HopsRecorded(const fs::path& mcap) {
  std::vector<Hop> hops;
  auto r = monitor::McapReader::Open(mcap.string());
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return hops;
  const std::optional<uint16_t> ch = (*r)->ChannelByTopic(monitor::topics::kLink);
  EXPECT_TRUE(ch.has_value()) << "no link channel";
  if (!ch) return hops;
  const Status st = (*r)->ForEach([&](const monitor::mcap::Message& m) {
    pb::LinkMessage s;
    constexpr uint32_t kProbe = 255;  // a new writer's hello (agent/robot_host_core.h), over no link
    if (m.channel_id == *ch && s.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())) &&
        s.type() != kProbe) {
      hops.push_back({s.deliver_ns() - s.delay_ns(), s.delay_ns(), s.src(), s.dst()});
    }
    return true;
  });
  EXPECT_TRUE(st.ok()) << st;
  return hops;
}

// The recording's interventions (/flotilla/intervention), as written.
std::vector<pb::AppliedIntervention> InterventionsRecorded(const fs::path& mcap) {
  std::vector<pb::AppliedIntervention> out;
  auto r = monitor::McapReader::Open(mcap.string());
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return out;
  const std::optional<uint16_t> ch = (*r)->ChannelByTopic(monitor::topics::kIntervention);
  if (!ch) return out;
  const Status st = (*r)->ForEach([&](const monitor::mcap::Message& m) {
    pb::AppliedIntervention x;
    if (m.channel_id == *ch && x.ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) out.push_back(x);
    return true;
  });
  EXPECT_TRUE(st.ok()) << st;
  return out;
}

// Eight processes in virtual time over a 0.5 s link; at 100 s the hops of
// robots 0-3 take 3 s, at 150 s robot 5's process is killed.
TEST(InterventionTest, AScheduleInVirtualTimeHappensAtItsTimesAndRunsAlike) {
  const fs::path dir = FreshDir("interventions");
  const fs::path schedule = WriteSchedule(dir);
  std::vector<std::string> histories;
  for (int i = 0; i < 2; ++i) {
    const fs::path run = dir / ("run-" + std::to_string(i));
    const Outcome o = swarm_testing::Run("tests/swarm/chain4_8.textproto", run, kDomain,
                                         {"--virtual-time", "--link-delay", "const:0.5", "--schedule",
                                          schedule.string(), "--record-links"});
    ASSERT_EQ(o.code, 0) << o.output;
    EXPECT_NE(o.output.find("intervention at 100 s: link of robots 0-3: delay const:3"), std::string::npos) << o.output;
    EXPECT_NE(o.output.find("intervention at 150 s: kill robots 5"), std::string::npos) << o.output;
    EXPECT_NE(o.output.find("robots killed by the schedule: [5]"), std::string::npos) << o.output;
    EXPECT_EQ(o.output.find("ended early"), std::string::npos) << "a planned kill is not an early end\n" << o.output;
    histories.push_back(ReadText(run / "history.pb"));
    const Outcome check = Shell(kBin + " check " + (run / "history.pb").string());
    EXPECT_EQ(check.code, 0) << check.output;

    // The world's account: both, at their times; robot 5 given up then.
    const nlohmann::json w = ReadJson(run / "world.json");
    ASSERT_EQ(w["interventions"].size(), 2u) << w.dump();
    EXPECT_DOUBLE_EQ(w["interventions"][0]["t"].get<double>(), 100.0);
    EXPECT_DOUBLE_EQ(w["interventions"][1]["t"].get<double>(), 150.0);
    EXPECT_EQ(w["killed_robots"], nlohmann::json::array({kKilled}));
    EXPECT_NE(ReadText(run / ("agent-" + std::to_string(kKilled) + ".log")).find("killed by the run's schedule at 150.000 s"),
              std::string::npos);

    // Every hop took the link in force when it was sent, at the sender.
    const std::vector<Hop> hops = HopsRecorded(run / "recording.mcap");
    int slow = 0, after_kill_from_killed = 0;
    for (const Hop& h : hops) {
      const bool changed = h.sent_ns >= kStepNs && (h.src <= 3 || h.dst <= 3);
      EXPECT_EQ(h.delay_ns, changed ? 3'000'000'000 : 500'000'000)
          << "hop " << h.src << " -> " << h.dst << " sent at " << h.sent_ns * 1e-9 << " s";
      slow += changed;
      if (h.src == kKilled && h.sent_ns >= 150'000'000'000) ++after_kill_from_killed;
    }
    EXPECT_GT(slow, 0) << "no hop after the change: the test says nothing";
    // The recording has both on a channel of their own, at their times.
    const std::vector<pb::AppliedIntervention> rec = InterventionsRecorded(run / "recording.mcap");
    ASSERT_EQ(rec.size(), 2u);
    EXPECT_EQ(rec[0].index(), 0u);
    EXPECT_DOUBLE_EQ(rec[0].t(), 100.0);
    EXPECT_EQ(rec[0].description(), "link of robots 0-3: delay const:3");
    EXPECT_TRUE(rec[1].intervention().kill());
    EXPECT_EQ(rec[1].intervention().robots(), "5");
    EXPECT_DOUBLE_EQ(rec[1].t(), 150.0);
    // And the history rebuilt from it has them as the world's has.
    auto reader = monitor::McapReader::Open((run / "recording.mcap").string());
    ASSERT_TRUE(reader.ok()) << reader.status();
    auto rebuilt = deploy::LoadRecordingHistory(**reader, "recording.mcap");
    auto world = deploy::LoadHistoryFile((run / "history.pb").string());
    ASSERT_TRUE(rebuilt.ok() && world.ok()) << rebuilt.status() << world.status();
    const auto& a = rebuilt->runs.at(0).history.interventions;
    const auto& b = world->runs.at(0).history.interventions;
    ASSERT_EQ(a.size(), b.size());
    for (size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].t, b[k].t);
      EXPECT_EQ(a[k].what.Describe(), b[k].what.Describe());
    }
    EXPECT_EQ(after_kill_from_killed, 0) << "the killed robot spoke after its death";
    ExpectNoneLeft(run);
  }
  EXPECT_EQ(histories[0], histories[1]) << "one seed and one schedule, two histories";
  Done(dir);
}

// Real time, --restart fresh: the killed process is started again by its
// host and its robot comes back fresh; the kill before is not its own.
TEST(InterventionTest, AKilledProcessStartedAgainLivesOn) {
  const fs::path dir = FreshDir("intervention-restart");
  const fs::path schedule = dir / "schedule.textproto";
  fs::create_directories(dir);
  std::ofstream(schedule) << "intervention { at_s: 40 robots: \"2\" kill: true }\n";
  const fs::path run = dir / "run";
  const Outcome o = Shell(kBin + " run " + kSrc + "/tests/swarm/chain4_8.textproto --out " + run.string() +
                          " --domain " + std::to_string(kDomain) +
                          " --rtf 50 --retry 5 --latch-timeout 300 --restart fresh --no-record --target-yield 2"
                          " --schedule " + schedule.string());
  ASSERT_EQ(o.code, 0) << o.output;
  EXPECT_EQ(o.output.find("ended early"), std::string::npos) << "a planned kill is not an early end\n" << o.output;
  EXPECT_NE(o.output.find("agent-2 starts again"), std::string::npos) << o.output;
  const nlohmann::json w = ReadJson(run / "world.json");
  EXPECT_EQ(w["killed_robots"], nlohmann::json::array({2}));
  EXPECT_EQ(w["restarted_processes"], 1) << w.dump();
  EXPECT_EQ(w["final_yield"], 2) << "the whole swarm's target: robot 2 came back";
  const std::string log = ReadText(run / "agent-2.log");
  size_t kills = 0;
  for (size_t at = log.find("killed by the run's schedule"); at != std::string::npos;
       at = log.find("killed by the run's schedule", at + 1)) {
    ++kills;
  }
  EXPECT_EQ(kills, 1u) << "the process started again killed itself too:\n" << log;
  const Outcome check = Shell(kBin + " check " + (run / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  ExpectNoneLeft(run);
  Done(dir);
}

}  // namespace
}  // namespace flotilla::swarm_testing
