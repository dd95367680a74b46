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
#include <thread>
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

// One process run of the scenario (seed `seed`, domain `domain`, the
// command line's `extra` flags) into `dir`: its time to the assembly as its
// world.json says, or nullopt with `why` set.
inline std::optional<double> ProcessTime(const std::string& extra, int domain, int seed, bool first,
                                         const std::filesystem::path& dir, std::string* why) {
  const std::string cmd = std::string(FLOTILLA_BIN) + " run " + CompareScenario() + " --domain " +
                          std::to_string(domain) + " --seed " + std::to_string(seed) + extra + " --out " + dir.string() +
                          " > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    *why = "the run of seed " + std::to_string(seed) + " failed: see " + dir.string();
    return std::nullopt;
  }
  std::ifstream in(dir / "world.json");
  const nlohmann::json w = nlohmann::json::parse(in, nullptr, false);
  if (!w.is_object() || w.value("final_yield", 0) != (first ? 1 : 2)) {
    *why = "the run of seed " + std::to_string(seed) + " did not reach the assembly: see " + dir.string();
    return std::nullopt;
  }
  return w[first ? "first_target_time_s" : "max_yield_time_s"].get<double>();
}

// `runs` process runs (seeds 100..), as many at once as `domains` has DDS
// domains (one each: runs side by side never hear each other). In virtual
// time a run is a function of its seed, so side by side changes nothing; in
// real time (compare_bench) one domain, one run at a time. nullopt, with
// `why` set, if a run failed or did not reach the assembly.
inline std::optional<std::vector<double>> ProcessTimes(const std::string& extra, const std::vector<int>& domains,
                                                       int runs, bool first, std::string* why) {
  const std::filesystem::path base =
      std::filesystem::temp_directory_path() / ("flotilla-compare-" + std::to_string(getpid()));
  std::vector<std::optional<double>> t(static_cast<size_t>(runs));
  std::vector<std::string> whys(domains.size());
  const int k = static_cast<int>(domains.size());
  for (int start = 0; start < runs; start += k) {
    std::vector<std::thread> side;
    for (int j = 0; j < k && start + j < runs; ++j) {
      const int run = start + j;
      side.emplace_back([&, run, j] {
        t[static_cast<size_t>(run)] = ProcessTime(extra, domains[static_cast<size_t>(j)], 100 + run, first,
                                                  base / std::to_string(run), &whys[static_cast<size_t>(j)]);
      });
    }
    for (std::thread& th : side) th.join();
    for (int j = 0; j < k && start + j < runs; ++j) {
      if (!t[static_cast<size_t>(start + j)]) {
        *why = whys[static_cast<size_t>(j)];
        return std::nullopt;
      }
    }
  }
  std::filesystem::remove_all(base);
  std::vector<double> out;
  for (const auto& x : t) out.push_back(*x);
  return out;
}

inline double Mean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x / static_cast<double>(v.size());
  return m;
}

}  // namespace flotilla::testing
