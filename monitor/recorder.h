// Records a run as MCAP while it goes (monitor/mcap_writer.h): every topic
// the monitor takes, each on its own channel, Protobuf-encoded with its
// schema (a FileDescriptorSet), log time = simulated time, publish time =
// the system clock when heard; the run's plan first (/flotilla/run); for a
// spatial world a foxglove.SceneUpdate channel (/tank/scene: robots as
// cubes coloured by sub-assembly), so that Foxglove's 3-D panel shows the
// tank; and every second a snapshot of all state (/flotilla/snapshot), from
// which a replay seeks. It flushes at least every second of wall time, so a
// crash keeps all but the last second. The first write error (a full disk)
// stops the recording, keeps what was written, and is reported.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <unordered_map>

#include "monitor/bus_batch.h"
#include "monitor/mcap_writer.h"
#include "monitor/run_description.h"
#include "monitor/tracker.h"

namespace flotilla::monitor {

// The channels of a recording.
namespace topics {
inline constexpr const char* kRun = "/flotilla/run";
inline constexpr const char* kRobotStatus = "/flotilla/robot_status";
inline constexpr const char* kRuleEvent = "/flotilla/rule_event";
inline constexpr const char* kPose = "/flotilla/pose";
inline constexpr const char* kWorldStatus = "/flotilla/world_status";
inline constexpr const char* kClock = "/flotilla/clock";
inline constexpr const char* kLatchState = "/flotilla/latch_state";
inline constexpr const char* kLink = "/flotilla/link";
inline constexpr const char* kIntervention = "/flotilla/intervention";  // pb::AppliedIntervention
inline constexpr const char* kSnapshot = "/flotilla/snapshot";
inline constexpr const char* kScene = "/tank/scene";
}  // namespace topics

struct RecorderOptions {
  std::string path;
  McapWriterOptions mcap;
  int64_t flush_every_ns = 1'000'000'000;     // wall
  int64_t snapshot_every_ns = 1'000'000'000;  // wall
};

class Recorder {
 public:
  // Creates the file and writes the run's plan (`plan`: a serialized RunPlan).
  static StatusOr<std::unique_ptr<Recorder>> Create(const RecorderOptions& o, const RunDescription& run,
                                                    const std::string& plan);
  ~Recorder();

  // Writes everything in the batch; `tracker` (may be null) colours the
  // scene by sub-assembly. After a write error it does nothing and returns it.
  Status Record(const BusBatch& b, const Tracker* tracker);
  Status Close();

  const Status& error() const { return writer_->error(); }
  const std::map<std::string, uint64_t>& counts() const { return counts_; }  // messages by topic
  const McapWriterStats& stats() const { return writer_->stats(); }
  const std::string& path() const { return writer_->path(); }

 private:
  Recorder(std::unique_ptr<McapWriter> w, const RunDescription& run, const RecorderOptions& o);
  uint16_t Channel(const std::string& topic, const google::protobuf::Descriptor* type);
  Status Put(const std::string& topic, uint64_t log_ns, uint64_t publish_ns, const google::protobuf::Message& m);
  Status Scene(const pb::PoseBlock& p, uint64_t publish_ns, const Tracker* t);
  Status Snapshot(int64_t sim_ns, uint64_t publish_ns, const Tracker* t);

  std::unique_ptr<McapWriter> writer_;
  RunDescription run_;
  RecorderOptions o_;
  std::map<std::string, uint16_t> channels_;
  std::map<std::string, uint16_t> schemas_;
  std::map<std::string, uint64_t> counts_;
  std::map<uint16_t, uint32_t> sequence_;
  // The latest state, for snapshots.
  std::map<uint32_t, pb::RobotStatus> robots_;
  std::map<uint32_t, pb::PoseBlock> poses_;
  pb::WorldStatus world_;
  int64_t last_sim_ns_ = 0;
  // Log times: the largest written, and the least a message recorded after
  // the last snapshot may take. A replay that seeks starts from a snapshot
  // and reads what was logged after its time: what reached the monitor late
  // (a leaving stamped when it was heard, a status overtaken) is logged
  // just after the snapshot it missed, never before it.
  uint64_t max_log_ns_ = 0, after_snapshot_ns_ = 0;
  int64_t last_flush_ns_ = 0, last_snapshot_ns_ = 0;
};

// A FileDescriptorSet of `type`'s file and every file it imports (the
// schema of a Protobuf channel, for MCAP and Foxglove).
std::string DescriptorSetOf(const google::protobuf::Descriptor* type);

}  // namespace flotilla::monitor
