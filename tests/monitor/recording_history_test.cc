// A history rebuilt from a recording: a rule event heard twice (a durable
// writer's history delivered again after a new match) counts once, while
// an event of the same robot with another sequence number, time or
// transaction is a new one.
#include "monitor/recording_history.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "monitor/recorder.h"
#include "synth/synthesis.h"
#include "tests/synth/test_targets.h"

namespace flotilla::monitor {
namespace {

namespace fs = std::filesystem;
constexpr int64_t kNsPerS = 1'000'000'000;

pb::RuleEvent Half(uint32_t robot, uint32_t peer, bool coordinator, uint64_t txn, uint64_t seq, int64_t t_ns) {
  pb::RuleEvent e;
  e.set_robot(robot);
  e.set_peer(peer);
  e.set_kind(0);
  e.set_coordinator(coordinator);
  e.set_txn(txn);
  e.set_seq(seq);
  e.set_slot(1);
  e.set_sim_time_ns(t_ns);
  return e;
}

TEST(RecordingHistoryTest, AnEventHeardTwiceCountsOnce) {
  RunDescription d;
  d.target = synth::testing::Named("chain4");
  d.ruleset = synth::Synthesize(d.target, synth::SynthOptions{})->ruleset;
  d.modules = 4;
  pb::RunPlan plan;
  plan.set_modules(4);
  plan.SerializeToString(&d.plan);
  const fs::path path = fs::temp_directory_path() / ("flotilla-recording-history-" + std::to_string(getpid()) + ".mcap");
  RecorderOptions o;
  o.path = path.string();
  auto rec = Recorder::Create(o, d, d.plan);
  ASSERT_TRUE(rec.ok()) << rec.status().message();
  Tracker tracker(d.ruleset, d.target, 4);
  // Both halves of transaction 7 at 10 s; both heard again at 11 s (wall);
  // then robot 0's next transaction, 8, whose peer's half comes later.
  for (int s = 10; s <= 12; ++s) {
    BusBatch b;
    b.wall_ns = b.unix_ns = s * kNsPerS;
    if (s <= 11) {
      b.events.push_back(Half(0, 1, true, 7, 1, 10 * kNsPerS));
      b.events.push_back(Half(1, 0, false, 7, 1, 10 * kNsPerS + 1000));
    } else {
      b.events.push_back(Half(0, 2, true, 8, 2, 12 * kNsPerS));
      b.events.push_back(Half(2, 0, false, 8, 1, 12 * kNsPerS + 1000));
    }
    ASSERT_TRUE((*rec)->Record(b, &tracker).ok());
  }
  ASSERT_TRUE((*rec)->Close().ok());

  auto reader = McapReader::Open(path.string());
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  auto h = HistoryFromRecording(**reader, d.ruleset, d.target, 4);
  ASSERT_TRUE(h.ok()) << h.status().message();
  ASSERT_EQ(h->applications.size(), 2u);
  EXPECT_EQ(h->applications[0].txn, 7u);
  EXPECT_EQ(h->applications[0].robot_c, 0);
  EXPECT_EQ(h->applications[0].robot_p, 1);
  EXPECT_EQ(h->applications[1].txn, 8u);
  EXPECT_EQ(h->applications[1].robot_p, 2);
  fs::remove(path);
}

}  // namespace
}  // namespace flotilla::monitor
