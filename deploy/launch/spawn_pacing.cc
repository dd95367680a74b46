#include "deploy/launch/spawn_pacing.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>

namespace flotilla::deploy::launch {
namespace {

constexpr auto kLeast = std::chrono::milliseconds(20);
constexpr auto kMost = std::chrono::milliseconds(300);

// Runnable tasks now (this one among them); -1 if unknown.
int ProcsRunning() {
  std::ifstream in("/proc/stat");
  for (std::string key; in >> key;) {
    if (key == "procs_running") {
      int n = -1;
      in >> n;
      return n;
    }
    in.ignore(1 << 16, '\n');
  }
  return -1;
}

}  // namespace

void PaceSpawn(int started) {
  if (started == 0 || started % kSpawnWave != 0) return;
  const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
  const auto begin = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(kLeast);
  while (std::chrono::steady_clock::now() - begin < kMost) {
    const int running = ProcsRunning();
    if (running < 0 || running <= cores) return;  // this process is one of them
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace flotilla::deploy::launch
