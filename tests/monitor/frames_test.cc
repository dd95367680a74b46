// The dashboard's frames: a client gets a keyframe first, then only what
// changed against what it was sent, so that skipped scenes (the latest
// scene wins) leave no gap; the layout is decoded here independently of
// the encoder (monitor/frames.h documents it).
#include "monitor/frames.h"

#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>

namespace flotilla::monitor {
namespace {

struct Decoded {
  int flags = 0;
  uint32_t robots = 0, changed = 0;
  double t = 0, scale = 0;
  std::vector<int16_t> x;
  std::vector<uint32_t> ids, labels;
};

template <typename T>
T Read(const std::string& b, size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);  // little-endian host
  return v;
}

Decoded Decode(const std::string& b) {
  Decoded d;
  EXPECT_GE(b.size(), kRobotHeaderBytes);
  EXPECT_EQ(Read<uint8_t>(b, 0), 1);
  d.flags = Read<uint8_t>(b, 1);
  d.robots = Read<uint32_t>(b, 4);
  d.changed = Read<uint32_t>(b, 8);
  d.t = Read<double>(b, 16);
  d.scale = Read<double>(b, 40);
  size_t at = kRobotHeaderBytes;
  if (d.flags & 1) {
    for (uint32_t i = 0; i < d.robots; ++i, at += kPoseRecordBytes) d.x.push_back(Read<int16_t>(b, at));
    at = kRobotHeaderBytes + d.robots * kPoseRecordBytes + (d.robots * kPoseRecordBytes) % 4;
  }
  for (uint32_t k = 0; k < d.changed; ++k, at += kRobotRecordBytes) {
    d.ids.push_back(Read<uint32_t>(b, at));
    d.labels.push_back(Read<uint32_t>(b, at + 4));
  }
  EXPECT_EQ(at, b.size());
  return d;
}

Scene MakeTestScene(uint64_t seq, int robots, bool spatial) {
  Scene s;
  s.seq = seq;
  s.run_version = 1;
  s.hello = std::make_shared<const std::string>("{\"type\":\"hello\"}");
  s.sim_t = static_cast<double>(seq);
  s.spatial = spatial;
  s.pose_scale_m = 0.001;
  s.pose_seq = seq;
  s.robots.resize(robots);
  if (spatial) {
    for (int r = 0; r < robots; ++r) {
      s.qx.push_back(static_cast<int16_t>(r * 10));
      s.qy.push_back(0);
      s.qyaw.push_back(0);
    }
  }
  s.run_json = "{\"t\":" + std::to_string(seq) + "}";
  s.tables_version = 1;
  s.tables_json = std::make_shared<const std::string>("{\"firings\":[]}");
  s.layout_version = 1;
  s.assemblies_json = std::make_shared<const std::string>("{\"free\":3,\"list\":[]}");
  return s;
}

TEST(FramesTest, AClientGetsTheHelloAndAKeyframeFirst) {
  ClientFrames c;
  Scene s = MakeTestScene(1, 3, true);
  const std::vector<Frame> f = EncodeScene(s, c);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_FALSE(f[0].binary);
  EXPECT_EQ(f[0].data, *s.hello);
  ASSERT_TRUE(f[1].binary);
  const Decoded d = Decode(f[1].data);
  EXPECT_EQ(d.flags, 3);  // poses and a keyframe
  EXPECT_EQ(d.robots, 3u);
  EXPECT_EQ(d.changed, 3u);
  EXPECT_EQ(d.x, (std::vector<int16_t>{0, 10, 20}));
  const nlohmann::json j = nlohmann::json::parse(f[2].data);
  EXPECT_EQ(j["type"], "state");
  EXPECT_TRUE(j.contains("tables"));
  EXPECT_TRUE(j.contains("assemblies"));
}

TEST(FramesTest, ThenOnlyWhatChangedAgainstWhatItWasSentEvenAcrossSkippedScenes) {
  ClientFrames c;
  Scene s1 = MakeTestScene(1, 8, false);
  EncodeScene(s1, c);
  Scene s2 = s1;
  s2.seq = 2;
  s2.robots[5].label_a = 9;
  Scene s3 = s2;
  s3.seq = 3;
  s3.robots[6].label_a = 4;
  // Scene 2 never reached this client (it was slow): scene 3 carries both changes.
  const std::vector<Frame> f = EncodeScene(s3, c);
  ASSERT_FALSE(f.empty());
  ASSERT_TRUE(f[0].binary);
  const Decoded d = Decode(f[0].data);
  EXPECT_EQ(d.flags, 0);
  EXPECT_EQ(d.ids, (std::vector<uint32_t>{5, 6}));
  EXPECT_EQ(d.labels, (std::vector<uint32_t>{9, 4}));
  // Nothing new: nothing sent.
  EXPECT_TRUE(EncodeScene(s3, c).empty());
}

TEST(FramesTest, AppendedListsAreSentFromWhereTheClientIs) {
  ClientFrames c;
  Scene s = MakeTestScene(1, 2, false);
  s.timeline = {{0.0, 0}, {5.0, 1}};
  s.faults = {Fault{0, 1.0, FaultKind::kLabelReset, {1}, "reset"}};
  EncodeScene(s, c);
  s.seq = 2;
  s.timeline.push_back({9.0, 2});
  s.faults.push_back(Fault{1, 2.0, FaultKind::kRobotLost, {0}, "lost"});
  s.run_json = "{\"t\":2}";
  const std::vector<Frame> f = EncodeScene(s, c);
  ASSERT_EQ(f.size(), 1u);
  const nlohmann::json j = nlohmann::json::parse(f[0].data);
  EXPECT_EQ(j["yield"]["from"], 2);
  EXPECT_EQ(j["yield"]["points"].size(), 1u);
  ASSERT_EQ(j["faults"]["items"].size(), 1u);
  EXPECT_EQ(j["faults"]["items"][0]["kind"], "robot_lost");
  EXPECT_FALSE(j.contains("tables")) << "unchanged";
}

TEST(FramesTest, ANewRunStartsTheClientOver) {
  ClientFrames c;
  Scene s = MakeTestScene(1, 2, true);
  EncodeScene(s, c);
  Scene next = MakeTestScene(2, 5, true);
  next.run_version = 2;
  const std::vector<Frame> f = EncodeScene(next, c);
  ASSERT_GE(f.size(), 2u);
  EXPECT_EQ(f[0].data, *next.hello);
  const Decoded d = Decode(f[1].data);
  EXPECT_EQ(d.flags, 3);
  EXPECT_EQ(d.robots, 5u);
}

}  // namespace
}  // namespace flotilla::monitor
