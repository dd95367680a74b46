// The same scenario run by the in-process agent level (virtual time) and by
// a swarm of processes over DDS gives statistically compatible assembly
// times: two-sample Kolmogorov-Smirnov on the simulated time to an assembly,
// 30 process runs against 400 in-process runs; to the maximum yield at zero
// link delay in real time, and to the first chain over a delayed, lossy
// link in the processes' virtual time (where one seed gives one run, though
// not the agent level's: see agent/PROTOCOL.md).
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

// `first`: the time to the first target (the process runs stop there);
// otherwise to the maximum yield.
void ExpectOneDistribution(const std::string& extra, int domain, const deploy::SimOverrides& link, bool first) {
  const std::string scenario = std::string(FLOTILLA_SOURCE_DIR) + "/tests/swarm/chain4_8.textproto";
  auto setup = deploy::LoadSimSetup(scenario, link);
  ASSERT_TRUE(setup.ok()) << setup.status().message();
  world::AgentOptions a = setup->agent;
  a.steps = 10'000'000;
  a.stop_at_yield = first ? 1 : a.modules / setup->target.size();
  const synth::Ruleset& rules = setup->rulesets.front().ruleset;
  std::vector<double> t_in;
  for (uint64_t i = 0; i < 400; ++i) {
    const world::AgentRunResult r = world::RunAgents(rules, setup->target, a, 7, i);
    const double t = first ? r.first_target_time_s : r.max_yield_time_s;
    if (t >= 0) t_in.push_back(t);
  }
  ASSERT_EQ(t_in.size(), 400u);

  std::vector<double> t_proc;
  const fs::path base = fs::temp_directory_path() / ("flotilla-compare-" + std::to_string(getpid()));
  for (int run = 0; run < 30; ++run) {
    const fs::path dir = base / std::to_string(run);
    const std::string cmd = std::string(FLOTILLA_BIN) + " run " + scenario + " --domain " + std::to_string(domain) +
                            " --seed " + std::to_string(100 + run) + extra + " --out " + dir.string() +
                            " > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << "run " << run << ": see " << dir;
    std::ifstream in(dir / "world.json");
    const nlohmann::json w = nlohmann::json::parse(in);
    ASSERT_EQ(w["final_yield"], first ? 1 : 2) << "run " << run;
    t_proc.push_back(w[first ? "first_target_time_s" : "max_yield_time_s"].get<double>());
  }
  fs::remove_all(base);
  const world::KsResult ks = world::KolmogorovSmirnov(t_in, t_proc);
  double mean_in = 0, mean_proc = 0;
  for (double t : t_in) mean_in += t / t_in.size();
  for (double t : t_proc) mean_proc += t / t_proc.size();
  const char* what = first ? "time to the first target" : "time to maximum yield";
  EXPECT_GT(ks.p_value, 0.01) << "D = " << ks.d << "; mean " << what << " " << mean_in << " s in process, "
                              << mean_proc << " s as processes";
  std::printf("%s: in process %.0f s (400 runs), processes %.0f s (30 runs); KS D = %.3f, p = %.3f\n", what,
              mean_in, mean_proc, ks.d, ks.p_value);
}

// At 150x a bus hop (0.2-0.7 ms wall) is 0.03-0.1 s simulated, against a
// mean of 186 s to the maximum yield and retries of 5 s: zero delay still.
// At 300x a CI machine's stalls (tens of wall ms for a starved process)
// once made the processes' mean 305 s, alone on the machine.
TEST(SwarmCompareTest, ProcessesAndInProcessAgreeOnAssemblyTime) { ExpectOneDistribution(" --rtf 150", 37, {}, false); }

TEST(SwarmCompareTest, ProcessesInVirtualTimeAndInProcessAgreeOverADelayedLossyLink) {
  deploy::SimOverrides link;
  link.link_delay = "uniform:0.2,1";
  link.loss = 0.2;
  // To the first chain: at these delays about one run in 200 builds a wrong
  // structure (issue 17's subject) and never reaches the maximum yield.
  ExpectOneDistribution(" --virtual-time --link-delay uniform:0.2,1 --loss 0.2 --target-yield 1", 19, link, true);
}

}  // namespace
}  // namespace flotilla
