// What a dashboard client is sent, encoded per client against what that
// client already has, so that a client that skipped scenes (it was slow:
// the latest scene wins) is brought up to date by the next frame, never
// left with a gap. Two WebSocket messages a scene:
//
//  - binary, the robots (little-endian; monitor/web/frames.js decodes it):
//      u8 kind = 1, u8 flags (1: poses follow, 2: a keyframe: every robot's
//      state follows), u16 0, u32 robots, u32 changed, u32 0,
//      f64 simulated time (s), i64 pose stamp (the world's CLOCK_MONOTONIC
//      at the newest pose's write, ns), i64 made (the monitor's
//      CLOCK_MONOTONIC when the scene was made, ns), f64 pose scale (m per
//      unit); then, if poses: robots x (i16 x, i16 y, u16 yaw in 2^-16
//      turns); then changed x (u32 robot, u32 l_a, u8 l_n, u8 latched mask,
//      u8 bonded mask, u8 flags, u32 sub-assembly key, u32 committed,
//      u32 aborted);
//  - text, JSON {"type": "state", "run": ..., and only what changed:
//      "tables", "assemblies", "yield": {"from", "points"} (appended points),
//      "faults": {"from", "items"} (appended faults)}.
// A client gets the run's "hello" first, and again when a new run begins.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "monitor/scene.h"

namespace flotilla::monitor {

inline constexpr size_t kRobotHeaderBytes = 48;
inline constexpr size_t kRobotRecordBytes = 24;
inline constexpr size_t kPoseRecordBytes = 6;

// What one client has been sent.
struct ClientFrames {
  uint64_t run_version = 0;  // 0: no hello yet
  uint64_t pose_seq = UINT64_MAX;
  std::vector<SceneRobot> robots;  // as last sent
  bool keyframe_sent = false;
  uint64_t tables_version = UINT64_MAX, layout_version = UINT64_MAX;
  size_t timeline_sent = 0;
  uint64_t next_fault = 0;
  std::string last_run_json;
};

// The messages for `scene`, in order: (is_binary, payload). Updates `c`
// as if they were all delivered.
struct Frame {
  bool binary = false;
  std::string data;
};
std::vector<Frame> EncodeScene(const Scene& scene, ClientFrames& c);

}  // namespace flotilla::monitor
