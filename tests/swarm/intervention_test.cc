// Interventions on a running swarm of processes (docs/interventions.md): a
// schedule's link change and kill happen at their exact simulated times in
// virtual time, two runs of one seed and one schedule give one history, and
// every hop the recording holds took the link then in force; in real time a
// killed process comes back fresh under --restart fresh; flotilla ctl acts
// on a running swarm live, in real and in virtual time.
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
    EXPECT_NE(o.output.find("robots killed by interventions: [5]"), std::string::npos) << o.output;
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
    EXPECT_NE(ReadText(run / ("agent-" + std::to_string(kKilled) + ".log")).find("killed by an intervention at 150.000 s"),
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
  for (size_t at = log.find("killed by an intervention"); at != std::string::npos;
       at = log.find("killed by an intervention", at + 1)) {
    ++kills;
  }
  EXPECT_EQ(kills, 1u) << "the process started again killed itself too:\n" << log;
  const Outcome check = Shell(kBin + " check " + (run / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  ExpectNoneLeft(run);
  Done(dir);
}

// Live, from the command line (flotilla ctl), in real time: a link change,
// a kill, pause, resume and stop, each answered with what the world did.
TEST(InterventionTest, FlotillaCtlActsOnARunningSwarm) {
  const fs::path dir = FreshDir("ctl");
  deploy::ProcessGroup g;
  ASSERT_TRUE(Launch(g, dir, kDomain, {"--rtf", "50", "--no-record"}));
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "launcher.log");
  const std::string ctl = kBin + " ctl " + dir.string();
  const Outcome link = Shell(ctl + " link --robots 0-11 --delay const:2 --loss 0.1");
  EXPECT_EQ(link.code, 0) << link.output;
  EXPECT_NE(link.output.find("flotilla ctl: intervention 0 at "), std::string::npos) << link.output;
  EXPECT_NE(link.output.find("link of robots 0-11: delay const:2, loss 0.1"), std::string::npos) << link.output;
  const Outcome kill = Shell(ctl + " kill --robots 3");
  EXPECT_EQ(kill.code, 0) << kill.output;
  EXPECT_NE(kill.output.find("intervention 1 at "), std::string::npos) << kill.output;
  const Outcome pause = Shell(ctl + " pause");
  EXPECT_EQ(pause.code, 0) << pause.output;
  EXPECT_NE(pause.output.find("flotilla ctl: paused at "), std::string::npos) << pause.output;
  EXPECT_EQ(Shell(ctl + " resume").code, 0);
  // Bad input is refused before anything is sent.
  const Outcome bad = Shell(ctl + " kill --robots 30");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("robot 30 is not in the swarm"), std::string::npos) << bad.output;
  const Outcome nothing = Shell(ctl + " link --robots 1");
  EXPECT_EQ(nothing.code, 2) << nothing.output;
  const Outcome stop = Shell(ctl + " stop");
  EXPECT_EQ(stop.code, 0) << stop.output;
  const auto ended = g.WaitAll(30);
  EXPECT_TRUE(ended) << ReadText(dir / "launcher.log");
  const nlohmann::json w = ReadJson(dir / "world.json");
  ASSERT_EQ(w["interventions"].size(), 2u) << w.dump();
  EXPECT_EQ(w["interventions"][0]["what"], "link of robots 0-11: delay const:2, loss 0.1");
  EXPECT_EQ(w["interventions"][1]["what"], "kill robots 3");
  EXPECT_LE(w["interventions"][0]["t"].get<double>(), w["interventions"][1]["t"].get<double>());
  EXPECT_EQ(w["killed_robots"], nlohmann::json::array({3}));
  EXPECT_NE(ReadText(dir / "agent-3.log").find("killed by an intervention"), std::string::npos);
  EXPECT_NE(ReadText(dir / "agent-7.log").find("live intervention 0 at"), std::string::npos)
      << "every agent takes a live link change";
  const Outcome check = Shell(kBin + " check " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  // After its end: nobody answers.
  const Outcome late = Shell(ctl + " pause --wait 2");
  EXPECT_NE(late.code, 0) << late.output;
  EXPECT_NE(late.output.find("has the run ended?"), std::string::npos) << late.output;
  ExpectNoneLeft(dir);
  Done(dir);
}

// A live kill under --restart fresh: the process started again hears the
// kill before it (the topic is durable) and lives on.
TEST(InterventionTest, AProcessKilledLiveAndStartedAgainLivesOn) {
  const fs::path dir = FreshDir("ctl-restart");
  deploy::ProcessGroup g;
  // Ends at a simulated time (15 s of wall time), whatever the assembly does.
  ASSERT_TRUE(Launch(g, dir, kDomain, {"--rtf", "50", "--restart", "fresh", "--no-record", "--time-limit", "750"}));
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "launcher.log");
  const Outcome kill = Shell(kBin + " ctl " + dir.string() + " kill --robots 2");
  ASSERT_EQ(kill.code, 0) << kill.output;
  EXPECT_TRUE(g.WaitAll(120)) << ReadText(dir / "launcher.log");
  const nlohmann::json w = ReadJson(dir / "world.json");
  EXPECT_EQ(w["killed_robots"], nlohmann::json::array({2}));
  EXPECT_EQ(w["restarted_processes"], 1) << w.dump();
  const std::string log = ReadText(dir / "agent-2.log");
  size_t kills = 0;
  for (size_t at = log.find("killed by an intervention"); at != std::string::npos;
       at = log.find("killed by an intervention", at + 1)) {
    ++kills;
  }
  EXPECT_EQ(kills, 1u) << "the process started again killed itself too:\n" << log;
  ExpectNoneLeft(dir);
  Done(dir);
}

// Live in virtual time: carried out between rounds, at the world's time;
// every hop sent from then on takes the new link exactly.
TEST(InterventionTest, ALiveInterventionInVirtualTimeHoldsFromItsTime) {
  const fs::path dir = FreshDir("ctl-virtual");
  deploy::ProcessGroup g;
  ASSERT_TRUE(Launch(g, dir, kDomain, {"--virtual-time", "--link-delay", "const:1", "--record-links",
                                       "--target-yield", "2"}));
  ASSERT_TRUE(WaitForClock(dir)) << ReadText(dir / "launcher.log");
  const Outcome link = Shell(kBin + " ctl " + dir.string() + " link --robots 0-5 --delay const:4");
  ASSERT_EQ(link.code, 0) << link.output;
  const Outcome kill = Shell(kBin + " ctl " + dir.string() + " kill --robots 9");
  ASSERT_EQ(kill.code, 0) << kill.output;
  EXPECT_TRUE(g.WaitAll(120)) << ReadText(dir / "launcher.log");
  const nlohmann::json w = ReadJson(dir / "world.json");
  ASSERT_EQ(w["interventions"].size(), 2u) << w.dump();
  const int64_t at = std::llround(w["interventions"][0]["t"].get<double>() * 1e9);
  EXPECT_EQ(w["killed_robots"], nlohmann::json::array({9}));
  int changed = 0;
  for (const Hop& h : HopsRecorded(dir / "recording.mcap")) {
    const bool named = h.src <= 5 || h.dst <= 5;
    if (h.sent_ns >= at && named) {
      EXPECT_EQ(h.delay_ns, 4'000'000'000) << h.src << " -> " << h.dst << " at " << h.sent_ns * 1e-9;
      ++changed;
    } else if (h.sent_ns < at) {
      EXPECT_EQ(h.delay_ns, 1'000'000'000) << h.src << " -> " << h.dst << " at " << h.sent_ns * 1e-9;
    }
  }
  EXPECT_GT(changed, 0) << "no hop after the change";
  // The history rebuilt from the recording has the live ones too.
  auto reader = monitor::McapReader::Open((dir / "recording.mcap").string());
  ASSERT_TRUE(reader.ok()) << reader.status();
  auto rebuilt = deploy::LoadRecordingHistory(**reader, "recording.mcap");
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.status();
  const auto& live = rebuilt->runs.at(0).history.interventions;
  ASSERT_EQ(live.size(), 2u);
  EXPECT_EQ(live[0].what.Describe(), "link of robots 0-5: delay const:4");
  EXPECT_EQ(live[1].what.Describe(), "kill robots 9");
  EXPECT_EQ(std::llround(live[0].t * 1e9), at);
  const Outcome check = Shell(kBin + " check --max-disagreement 120 " + (dir / "history.pb").string());
  EXPECT_EQ(check.code, 0) << check.output;
  ExpectNoneLeft(dir);
  Done(dir);
}

}  // namespace
}  // namespace flotilla::swarm_testing
