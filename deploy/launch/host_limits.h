// What this host can run, read before a swarm starts: threads and processes
// (pid_max, threads-max, the user's RLIMIT_NPROC, a cgroup's pids.max, less
// what runs already) and memory (MemAvailable, a cgroup's memory limit).
// A swarm that does not fit is refused with the limit named and the cure,
// before one process is spawned.
#pragma once

#include <cstdint>
#include <string>

#include "synth/status.h"

namespace flotilla::deploy {

struct HostLimits {
  int64_t tasks_free = -1;         // threads that may still be created; -1: unknown
  std::string tasks_limit;         // which limit that is ("kernel.pid_max", "cgroup pids.max", ...)
  int64_t memory_free_bytes = -1;  // -1: unknown
  std::string memory_limit;
};

HostLimits ReadHostLimits();

// Measured here: a flotilla-agent runs 9 threads (Cyclone's and its own) in
// 16 MiB resident; with a margin for the scaling mode's controllers.
inline constexpr int kThreadsPerProcess = 12;
inline constexpr int64_t kBytesPerProcess = 24ll << 20;
inline constexpr int64_t kBytesPerRobot = 64ll << 10;

// Whether `processes` flotilla processes holding `robots` robots fit: an
// InvalidArgument naming the limit and what to do otherwise.
Status CheckFitsHost(const HostLimits& h, int processes, int robots);

}  // namespace flotilla::deploy
