// The launcher's eye on the bus (`flotilla run`): the world's status for
// the progress line, how many poses a spatial world published, and the stop
// request it sends the world. A DDS adapter.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <set>

#include "flotilla.h"
#include "idl/bus.h"
#include "synth/status.h"

namespace flotilla::deploy {

class RunObserver {
 public:
  static StatusOr<RunObserver> Open(uint32_t domain);
  // The newest world status since the last poll, if any came.
  std::optional<flotilla_dds_WorldStatus> Poll();
  void Stop(uint32_t run_id);
  // Poses a spatial world published: how many, of how many robots.
  uint64_t pose_samples() const { return pose_samples_; }
  size_t pose_robots() const { return pose_robots_.size(); }

 private:
  explicit RunObserver(bus::Participant pp) : pp_(std::move(pp)) {}
  bus::Participant pp_;
  bus::Entity status_r_, control_w_, pose_r_;
  uint64_t pose_samples_ = 0;
  std::set<uint32_t> pose_robots_;
};

}  // namespace flotilla::deploy
