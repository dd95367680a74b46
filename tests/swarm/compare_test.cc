// The same scenario run by the in-process agent level (virtual time) and by
// a swarm of processes over DDS gives statistically compatible assembly
// times at zero link delay: two-sample Kolmogorov-Smirnov on the simulated
// time to the maximum yield, 30 process runs against 400 in-process runs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "deploy/scenario_io.h"
#include "world/agent_world.h"
#include "world/yield_stats.h"

namespace flotilla {
namespace {

namespace fs = std::filesystem;

TEST(SwarmCompareTest, ProcessesAndInProcessAgreeOnAssemblyTime) {
  const std::string scenario = std::string(FLOTILLA_SOURCE_DIR) + "/tests/swarm/chain4_8.textproto";
  auto setup = deploy::LoadSimSetup(scenario, {});
  ASSERT_TRUE(setup.ok()) << setup.status().message();
  world::AgentOptions a = setup->agent;
  a.steps = 10'000'000;
  a.stop_at_yield = a.modules / setup->target.size();
  const synth::Ruleset& rules = setup->rulesets.front().ruleset;
  std::vector<double> t_in;
  for (uint64_t i = 0; i < 400; ++i) {
    const world::AgentRunResult r = world::RunAgents(rules, setup->target, a, 7, i);
    if (r.max_yield_time_s >= 0) t_in.push_back(r.max_yield_time_s);
  }
  ASSERT_EQ(t_in.size(), 400u);

  std::vector<double> t_proc;
  const fs::path base = fs::temp_directory_path() / ("flotilla-compare-" + std::to_string(getpid()));
  for (int run = 0; run < 30; ++run) {
    const fs::path dir = base / std::to_string(run);
    const std::string cmd = std::string(FLOTILLA_BIN) + " run " + scenario + " --domain 215 --seed " +
                            std::to_string(100 + run) + " --out " + dir.string() + " > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << "run " << run << ": see " << dir;
    std::ifstream in(dir / "world.json");
    const nlohmann::json w = nlohmann::json::parse(in);
    ASSERT_EQ(w["final_yield"], 2) << "run " << run;
    t_proc.push_back(w["max_yield_time_s"].get<double>());
  }
  fs::remove_all(base);
  const world::KsResult ks = world::KolmogorovSmirnov(t_in, t_proc);
  double mean_in = 0, mean_proc = 0;
  for (double t : t_in) mean_in += t / t_in.size();
  for (double t : t_proc) mean_proc += t / t_proc.size();
  EXPECT_GT(ks.p_value, 0.01) << "D = " << ks.d << "; mean time to maximum yield " << mean_in << " s in process, "
                              << mean_proc << " s as processes";
  std::printf("time to maximum yield: in process %.0f s (400 runs), processes %.0f s (30 runs); KS D = %.3f, p = %.3f\n",
              mean_in, mean_proc, ks.d, ks.p_value);
}

}  // namespace
}  // namespace flotilla
