// What the process-swarm benchmarks share: a run of the chain scenario with
// its CPU and memory sampled while it runs, ddsperf beside it, and the
// figures read back from its summary. Prints nothing, asserts nothing.
#pragma once

#include <filesystem>
#include <functional>
#include <initializer_list>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "deploy/launch/process_group.h"

namespace flotilla::bench {

// The whole machine's busy and total jiffies (/proc/stat).
struct CpuSample {
  unsigned long long busy = 0, total = 0;
};
CpuSample ReadCpu();

// Sum of Rss and Pss (MiB) over the pids of a run folder's processes.txt
// (of this host), or over its robot processes only.
std::pair<double, double> Memory(const std::filesystem::path& dir, bool agents_only = false);

nlohmann::json ReadJson(const std::filesystem::path& p);
std::string Slurp(const std::filesystem::path& p);

// A number at `path` in `j`, -1 if it is not there.
double Num(const nlohmann::json& j, std::initializer_list<const char*> path);

// ddsperf ping/pong on `domain` for `seconds` (flat out, or at `rate`
// such as "27Hz"), started now; Finish() waits for it and gives its one-way
// latency (it prints RTT/2): the median over its seconds of p50 and p99, us.
class Ddsperf {
 public:
  Ddsperf(int domain, int seconds, const std::string& rate = "");
  std::pair<double, double> Finish();

 private:
  std::filesystem::path dir_;
  int seconds_;
  deploy::ProcessGroup g_;
};

struct SwarmRun {
  nlohmann::json summary;
  std::string history;   // history.pb's bytes
  double cpu_busy = -1;  // fraction of all cores while running
  // Cores kept busy over the same window by the robot processes together,
  // and by the world: from each process's own utime + stime.
  double agents_cores = -1, world_cores = -1;
  int agent_processes = 0;
  double rss_mib = 0, pss_mib = 0;
  double agents_rss_mib = 0;  // the robot processes' Rss together
};

// A run of `scenario` (a path under the source tree) with `args`, stopped
// after `wall_s`; CPU is sampled over `window_s` from a second after the
// clock starts, and memory then. `on_clock` runs when the clock starts.
SwarmRun Swarm(const std::string& tag, const std::vector<std::string>& args, double wall_s,
               const std::function<void()>& on_clock = {}, double window_s = 3,
               const std::string& scenario = "deploy/scenarios/swarm_chain.textproto");

}  // namespace flotilla::bench
