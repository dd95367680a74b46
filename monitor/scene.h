// One tick of what the dashboard shows, copied out of the tracker on the
// monitor's thread and then shared, read-only, by every client's sender
// (which encodes it against what its own client last got: frames.h). Poses
// are quantized once per scene, not once per client.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "monitor/run_description.h"
#include "monitor/source.h"
#include "monitor/tracker.h"

namespace flotilla::monitor {

// A robot's state as the dashboard draws it (poses apart).
struct SceneRobot {
  uint32_t label_a = 0;
  uint8_t label_n = 0, latched = 0, bonded = 0, flags = 0;
  uint32_t assembly = 0;  // its sub-assembly's lowest robot id (the colour key)
  uint32_t committed = 0, aborted = 0;
  friend bool operator==(const SceneRobot&, const SceneRobot&) = default;
};
// SceneRobot.flags
inline constexpr uint8_t kSeen = 1, kLost = 2, kBusy = 4, kHasPose = 8, kInTarget = 16, kEnded = 32;

// What the monitor says of its own connection to the run.
struct MonitorState {
  std::string bus = "joining";  // joining, waiting (no run yet), connected
  int writers_matched = 0;
  double joined_at_s = -1;      // simulated time when this monitor first heard the run
  uint64_t rejected = 0;        // samples from the bus that failed validation
  std::optional<TimelineState> timeline;  // a replay's
  std::string notice;           // what came of the page's last intervention ("" none)
};

struct Scene {
  uint64_t seq = 0;
  uint64_t run_version = 0;     // bumped when a new run is described (clients get a new hello)
  std::shared_ptr<const std::string> hello;  // JSON, for clients that have not had this run's
  double sim_t = 0;
  int64_t made_ns = 0;          // the monitor's CLOCK_MONOTONIC when the scene was made
  // Poses (spatial worlds): quantized to int16 in units of pose_scale_m
  // metres and yaw to 2^16 parts of a turn; pose_seq changes when they do.
  bool spatial = false;
  double pose_scale_m = 1;
  uint64_t pose_seq = 0;
  int64_t pose_stamp_ns = 0;    // the world's CLOCK_MONOTONIC when it wrote the newest of them
  std::vector<int16_t> qx, qy;
  std::vector<uint16_t> qyaw;
  std::vector<SceneRobot> robots;
  // The rest as JSON, each with the version it was rendered at and when:
  // tables and sub-assemblies are rendered again at most every
  // kTablesEveryNs and kLayoutEveryNs (a large swarm changes every frame).
  std::string run_json;         // small, every scene
  uint64_t tables_version = 0;
  int64_t tables_made_ns = 0;
  std::shared_ptr<const std::string> tables_json;
  uint64_t layout_version = 0;
  int64_t layout_made_ns = 0;
  std::shared_ptr<const std::string> assemblies_json;
  std::vector<std::pair<double, int>> timeline;  // yield at every change
  std::vector<Fault> faults;    // the newest, oldest first
};

inline constexpr int64_t kTablesEveryNs = 250'000'000;
inline constexpr int64_t kLayoutEveryNs = 200'000'000;

// Poses and pose stamps the tracker does not keep.
struct PoseState {
  uint64_t seq = 0;
  int64_t stamp_ns = 0;
};

// Builds the scene; `previous` (may be null) lends the JSON parts that did
// not change.
std::shared_ptr<const Scene> MakeScene(const Tracker& t, const RunDescription& d, const MonitorState& m,
                                       const PoseState& poses, uint64_t run_version,
                                       std::shared_ptr<const std::string> hello, const Scene* previous,
                                       uint64_t seq, int64_t now_ns);

// The hello a client gets first (and again for each new run): the ruleset,
// the target, the world, the flow field; JSON.
std::string HelloJson(const RunDescription& d, bool token_required, bool controls = true);

}  // namespace flotilla::monitor
