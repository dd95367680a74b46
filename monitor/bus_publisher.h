// A recording played onto a DDS domain (`flotilla replay --publish D`):
// the reverse of the bus observer, it writes every sample of each batch as
// the run's world and robots did (robot status with liveliness, rule events
// in the world's partition, poses, the world's status and clock, latch
// states in the processes' partitions, the run's description), so that any
// live monitor or DDS tool on the domain sees the recorded run as if live.
// A DDS adapter.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "monitor/bus_batch.h"
#include "synth/status.h"

namespace flotilla::monitor {

class BusPublisher {
 public:
  // `plan`: the run's serialized RunPlan (its description on the bus);
  // `robots_per_process`: which partition each robot's latch states go to.
  static StatusOr<std::unique_ptr<BusPublisher>> Create(uint32_t domain, uint32_t run_id, const std::string& plan,
                                                        int robots_per_process);
  virtual ~BusPublisher() = default;
  virtual void Publish(const BusBatch& b) = 0;
};

}  // namespace flotilla::monitor
