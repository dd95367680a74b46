// The launcher's eye on the bus (`flotilla run`): the world's status for
// the progress line (from this run's world only), how many poses a spatial
// world published, and the stop request it sends the world (signed with the
// run's control key). A DDS adapter.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <set>

#include "flotilla.h"
#include "idl/bus.h"
#include "idl/control_auth.h"
#include "idl/sender.h"
#include "synth/status.h"

namespace flotilla::deploy {

class RunObserver {
 public:
  // `security`: a secure run's launcher credentials.
  static StatusOr<RunObserver> Open(uint32_t domain, uint32_t run_id, const bus::ControlKey& key,
                                    const std::optional<bus::SecurityFiles>& security = std::nullopt);
  // The newest world status since the last poll, if any came.
  std::optional<flotilla_dds_WorldStatus> Poll();
  void Stop();
  // Poses a spatial world published: how many, of how many robots.
  uint64_t pose_samples() const { return pose_samples_; }
  size_t pose_robots() const { return pose_robots_.size(); }

 private:
  RunObserver(bus::Participant pp, uint32_t run_id, const bus::ControlKey& key)
      : pp_(std::move(pp)), run_id_(run_id), key_(key) {}
  bus::Participant pp_;
  uint32_t run_id_;
  bus::ControlKey key_;
  bus::Entity status_r_, control_w_, pose_r_;
  bus::Senders status_s_, pose_s_;
  std::optional<dds_guid_t> world_;  // the first participant that writes this run's status as its world
  uint64_t pose_samples_ = 0;
  std::set<uint32_t> pose_robots_;
};

}  // namespace flotilla::deploy
