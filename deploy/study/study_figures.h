// The figures of a study (`flotilla run --runs/--sweep`): one run's, read
// back from a process run's summary.json or taken from an in-process agent
// level run, and what one value's runs give, in the columns of
// `flotilla sim --sweep` (deploy/study/run_study.h writes them).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace flotilla::deploy {

// `v` with `digits` decimals, as a study's files write their figures.
std::string Fixed(double v, int digits);

struct RunFigures {
  bool reached = false;             // the run's target yield, within its time limit
  int exit_code = -1;               // a process run's; the agent level: 0 reached, 1 not
  double final_yield = 0;
  double target_yield_time_s = -1;  // simulated; -1: not reached
  double wall_s = 0;
  double delay_error_p99_s = -1;    // a process run's link; -1: none measured
  double wrong = 0, aborted = 0, timeout_releases = 0, stale = 0, bonds_lost = 0;
  nlohmann::json row;               // for study.json
};

// A process run's figures from its folder's summary.json (none written:
// only the exit code).
RunFigures FiguresOfRunDir(const std::filesystem::path& run_dir, int exit_code);

struct ValueSummary {
  int runs = 0;
  double reached = 0, final_yield = 0, time_mean = 0, time_q50 = 0, wrong = 0, aborted = 0, timeout_releases = 0,
         stale = 0, bonds_lost = 0, delay_error_p99 = 0, wall = 0;
  int timed = 0;  // runs that reached the target
};

ValueSummary Summarize(const std::vector<RunFigures>& runs);
nlohmann::json ToJson(const ValueSummary& v);

// study.csv: its header (KEY the swarm's sweep key, or "value") and a row
// of one value at one level ("processes" or "agents").
std::string StudyCsvHeader(const std::string& key);
std::string StudyCsvRow(const std::string& ruleset, const std::string& level, const std::string& value,
                        const ValueSummary& m);

}  // namespace flotilla::deploy
