// The end of `flotilla run`: summary.json from what the run folder holds
// (the world's report, every agent's figures, read defensively: the summary
// must come out whatever a process left), and the text report.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

namespace flotilla::deploy {

// What the launcher knows of the run itself.
// How one process of the run ended; `host` names its host in a run over
// several (empty: the launcher's).
struct ProcessEnd {
  std::string name, host;
  int pid = -1;
  int exit_code = -1;
  int signal = 0;
};

struct RunFacts {
  std::string scenario_path, name;
  std::filesystem::path run_dir;
  uint32_t domain = 0, run_id = 0;
  int robots = 0, hosts = 0, robots_per_process = 1;
  bool hub = false;
  double real_time_factor = 0;
  bool virtual_time = false;        // time granted round by round: delays exact
  bool locked = false;              // the locked protocol (agent/PROTOCOL.md)
  int exit_code = 0;
  double wall_s = 0;
  std::vector<std::string> early;  // processes that ended before the world
  uint64_t pose_samples = 0;
  size_t pose_robots = 0;
  std::string dashboard_url;
  std::filesystem::path recording;  // empty: not recorded
  double smallest_delay_s = 0;      // of the link (deploy/report/delay_honesty.h); 0: none emulated
  double mean_delay_s = 0;
  double late_hop_s = 0;            // wall: a hop later than this beyond its delay is late
  std::vector<ProcessEnd> processes;
  nlohmann::json machines;  // a run over several hosts: each host's name, address and processes
};

// Reads the run folder (and the recording); writes history.pb from the
// recording when the world left none (it died).
nlohmann::json Summarize(const RunFacts& f);
void Report(const nlohmann::json& summary, std::ostream& out);

// The run's exit code for the world's (anything unexpected: the swarm failed).
int ExitForWorld(int world_code);
const char* OutcomeName(int code);
// 12345 s, 1.25 s, 3.4 ms, 25 us: seconds in the unit that reads best.
std::string Secs(double s);

}  // namespace flotilla::deploy
