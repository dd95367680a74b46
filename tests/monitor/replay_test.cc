// A replay's timeline on a recording the recorder wrote from scripted
// batches, with the wall clock injected: playing advances by speed x wall
// time, a seek starts over from the snapshot before the moment and brings
// the tracker's counts, a step stops at the next rule event, the next fault
// is found ahead.
#include "monitor/replay.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "monitor/observations.h"
#include "monitor/recorder.h"
#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"

namespace flotilla::monitor {
namespace {

namespace fs = std::filesystem;
constexpr int64_t kS = 1'000'000'000;

struct Recorded {
  fs::path path;
  RunDescription d;
};

// 100 s of a 4-robot run: statuses each second, a link at 10 s, updates at
// 20 s and 30 s, a label reset (a fault) at 60 s; one wall second of
// recording per simulated second (a snapshot each).
Recorded Record() {
  Recorded r;
  r.d.target = synth::testing::Named("chain4");
  r.d.ruleset = synth::Synthesize(r.d.target, synth::SynthOptions{})->ruleset;
  r.d.modules = 4;
  pb::RunPlan plan;
  plan.set_modules(4);
  plan.SerializeToString(&r.d.plan);
  r.path = fs::temp_directory_path() / ("flotilla-replay-test-" + std::to_string(getpid()) + ".mcap");
  RecorderOptions o;
  o.path = r.path.string();
  auto rec = Recorder::Create(o, r.d, r.d.plan);
  EXPECT_TRUE(rec.ok()) << rec.status().message();
  Tracker tracker(r.d.ruleset, r.d.target, 4);
  for (int s = 0; s <= 100; ++s) {
    BusBatch b;
    b.wall_ns = b.unix_ns = s * kS;
    for (int robot = 0; robot < 4; ++robot) {
      pb::RobotStatus& st = b.statuses.emplace_back();
      st.set_robot_id(static_cast<uint32_t>(robot));
      st.set_label_a(static_cast<uint32_t>(s));  // a new label each second: not a repeat (those are dropped)
      st.set_sim_time_ns(s * kS);
      st.set_seq(static_cast<uint64_t>(s + 1));
    }
    auto event = [&](uint32_t kind) {
      pb::RuleEvent& e = b.events.emplace_back();
      e.set_robot(0);
      e.set_peer(1);
      e.set_kind(kind);
      e.set_coordinator(true);
      e.set_txn(static_cast<uint64_t>(s));
      e.set_sim_time_ns(s * kS);
    };
    if (s == 10) event(0);
    if (s == 20 || s == 30) event(1);
    if (s == 60) event(3);
    pb::WorldStatus& w = b.worlds.emplace_back();
    w.set_sim_time_ns(s * kS);
    w.set_state(1);
    w.set_robots_alive(4);
    for (const pb::RobotStatus& st : b.statuses) tracker.OnRobotStatus(ToObs(st));
    for (const pb::RuleEvent& e : b.events) tracker.OnRuleEvent(ToObs(e, 0));
    EXPECT_TRUE((*rec)->Record(b, &tracker).ok());
  }
  EXPECT_TRUE((*rec)->Close().ok());
  return r;
}

TEST(ReplayTest, PlaysSeeksStepsAndFindsTheNextFault) {
  const Recorded r = Record();
  auto reader = McapReader::Open(r.path.string());
  ASSERT_TRUE(reader.ok());
  int64_t now = 0;
  ReplayOptions o;
  o.now = [&] { return now; };
  o.start_paused = true;
  o.speed = 10;
  auto replay = Replay::Open(std::move(reader).value(), 1, o);
  ASSERT_TRUE(replay.ok()) << replay.status().message();
  Replay& p = **replay;
  EXPECT_EQ(p.timeline()->end_s, 100);
  BusBatch b;
  // Paused: time does not move.
  now += kS;
  p.Poll(0, b);
  EXPECT_EQ(p.timeline()->position_s, 0);
  // Playing at 10x: a wall second is 10 simulated seconds of messages.
  p.Play();
  b.Clear();
  p.Poll(0, b);  // the clock's start
  b.Clear();
  now += kS;
  p.Poll(0, b);
  EXPECT_NEAR(p.timeline()->position_s, 10, 1e-6);
  EXPECT_EQ(b.statuses.size(), 4u * 10);  // seconds 1..10
  // A seek: the snapshot before 45 s, with the tracker's counts, then up to 45 s.
  p.Pause();
  p.Seek(45);
  BusBatch snap, span;
  p.Poll(0, snap);
  p.Poll(0, span);
  EXPECT_TRUE(snap.reset);
  ASSERT_TRUE(snap.restore.has_value());
  EXPECT_EQ(snap.restore->links(), 1u);    // the link at 10 s
  EXPECT_EQ(snap.restore->updates(), 2u);  // the updates at 20 s and 30 s
  EXPECT_EQ(snap.statuses.size(), 4u);
  EXPECT_NEAR(p.timeline()->position_s, 45, 1e-6);
  // A step stops at the next rule event: the reset at 60 s.
  p.StepToNextEvent();
  BusBatch step;
  p.Poll(0, step);
  EXPECT_NEAR(p.timeline()->position_s, 60, 1e-6);
  ASSERT_FALSE(step.events.empty());
  EXPECT_EQ(step.events.back().kind(), 3u);
  EXPECT_FALSE(p.timeline()->playing);
  // Back to the start, then to the next fault: the reset.
  p.Seek(0);
  p.Poll(0, b);
  p.Poll(0, b);
  ASSERT_TRUE(p.SeekToNextFault());
  BusBatch f1, f2;
  p.Poll(0, f1);
  p.Poll(0, f2);
  EXPECT_NEAR(p.timeline()->position_s, 60, 1e-6);
  EXPECT_FALSE(p.SeekToNextFault()) << "none after it";
  fs::remove(r.path);
}

}  // namespace
}  // namespace flotilla::monitor
