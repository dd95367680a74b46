// The simulated times to an assembly of one scenario, as the in-process
// agent level and as a swarm of processes (`flotilla run`) give them: what
// SwarmCompareTest compares in virtual time and compare_bench measures in
// real time. Header-only, for a test and a benchmark.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "deploy/io/scenario_io.h"
#include "world/agent_world.h"

namespace flotilla::testing {

// The scenario both levels run: 8 robots building chains of four.
inline std::string CompareScenario() { return std::string(FLOTILLA_SOURCE_DIR) + "/tests/swarm/chain4_8.textproto"; }

// `runs` agent-level runs (seed 7, streams 0..runs-1) of the scenario with
// `overrides`: each run's time to the first target (`first`) or to the
// maximum yield; a run that never got there gives none.
inline std::vector<double> InProcessTimes(const deploy::SimOverrides& overrides, int runs, bool first) {
  auto setup = deploy::LoadSimSetup(CompareScenario(), overrides);
  if (!setup.ok()) return {};
  world::AgentOptions a = setup->agent;
  a.steps = 10'000'000;
  a.stop_at_yield = first ? 1 : a.modules / setup->target.size();
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const world::AgentRunResult r = world::RunAgents(setup->rulesets.front().ruleset, setup->target, a, 7,
                                                     static_cast<uint64_t>(i));
    const double s = first ? r.first_target_time_s : r.max_yield_time_s;
    if (s >= 0) t.push_back(s);
  }
  return t;
}

// `runs` process runs (seeds 100..) with the command line's `extra` flags on
// DDS domain `domain`; the times as their world.json says; nullopt, with
// `why` set, if a run failed or did not reach the assembly.
inline std::optional<std::vector<double>> ProcessTimes(const std::string& extra, int domain, int runs, bool first,
                                                       std::string* why) {
  std::vector<double> t;
  const std::filesystem::path base =
      std::filesystem::temp_directory_path() / ("flotilla-compare-" + std::to_string(getpid()));
  for (int run = 0; run < runs; ++run) {
    const std::filesystem::path dir = base / std::to_string(run);
    const std::string cmd = std::string(FLOTILLA_BIN) + " run " + CompareScenario() + " --domain " +
                            std::to_string(domain) + " --seed " + std::to_string(100 + run) + extra + " --out " +
                            dir.string() + " > /dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      *why = "run " + std::to_string(run) + " failed: see " + dir.string();
      return std::nullopt;
    }
    std::ifstream in(dir / "world.json");
    const nlohmann::json w = nlohmann::json::parse(in, nullptr, false);
    if (!w.is_object() || w.value("final_yield", 0) != (first ? 1 : 2)) {
      *why = "run " + std::to_string(run) + " did not reach the assembly: see " + dir.string();
      return std::nullopt;
    }
    t.push_back(w[first ? "first_target_time_s" : "max_yield_time_s"].get<double>());
  }
  std::filesystem::remove_all(base);
  return t;
}

inline double Mean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x / static_cast<double>(v.size());
  return m;
}

}  // namespace flotilla::testing
