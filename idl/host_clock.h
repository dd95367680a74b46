// The wall clock the process swarm shares: CLOCK_MONOTONIC, and the boot id
// that says whether two processes share it (same host, same boot).
#pragma once

#include <cstdint>
#include <utility>

namespace flotilla::bus {

int64_t MonotonicNs();
// /proc/sys/kernel/random/boot_id as two 64-bit halves ({0, 0} if unreadable).
std::pair<uint64_t, uint64_t> BootId();

}  // namespace flotilla::bus
