// Agent processes are started in waves: a wave of 10, then a pause until
// the machine has taken them in (no more processes running than cores,
// read from /proc/stat's procs_running), at most 300 ms. A fixed 300 ms a
// wave made 250 processes wait 7.5 s for nothing on an idle machine; none
// at all starts them faster than the cores can set them up, and a process
// starved then misses its lease.
#pragma once

namespace flotilla::deploy::launch {

inline constexpr int kSpawnWave = 10;

// Before starting process number `started` (0, 1, ...): the pause its wave
// needs, if it opens one.
void PaceSpawn(int started);

}  // namespace flotilla::deploy::launch
