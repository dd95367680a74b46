#include "deploy/report/sim_ensemble.h"

#include <chrono>

namespace flotilla::deploy {

namespace {

// The agent level's own figures over its completed runs: times, the mean
// simulated time of each sample, the faults.
void SummarizeAgents(SimEnsemble& res) {
  std::vector<double> tmax, tfirst, tsum;
  std::vector<int> tcount;
  for (const AgentRun& run : res.agent_runs) {
    const world::AgentRunResult& x = run.result;
    if (x.max_yield_time_s >= 0) tmax.push_back(x.max_yield_time_s);
    if (x.first_target_time_s >= 0) tfirst.push_back(x.first_target_time_s);
    for (size_t k = 0; k < x.sample_time_s.size(); ++k) {
      if (tsum.size() <= k) {
        tsum.push_back(0);
        tcount.push_back(0);
      }
      tsum[k] += x.sample_time_s[k];
      ++tcount[k];
    }
    res.faults += x.faults;
  }
  res.max_yield_time_s = world::Describe(tmax);
  res.first_target_time_s = world::Describe(tfirst);
  for (size_t k = 0; k < tsum.size(); ++k) res.sample_time_s.push_back(tsum[k] / tcount[k]);
}

// The agent level: each run's own result beside its yield samples, which
// the ensemble collects; the runs that did not complete are dropped from
// both alike.
world::Ensemble RunAgentEnsemble(const SimSetup& s, const NamedRuleset& r, const SimEnsembleOptions& o,
                                 std::vector<AgentRun>& completed) {
  std::vector<world::AgentRunResult> extras(static_cast<size_t>(s.ensemble.runs));
  std::vector<char> done(extras.size(), 0);
  world::AgentOptions ao = s.agent;
  ao.record_history = o.keep_history;
  // Fewer runs than cores: the spare cores go into each run's tank.
  ao.tank.threads = world::ThreadsPerRun(s.ensemble);
  world::Ensemble e = world::RunEnsemble(
      [&](uint64_t i) {
        world::AgentOptions mine = ao;
        mine.trace = i == 0 ? o.trace : nullptr;  // run 0 only: a recording holds one run
        extras[i] = world::RunAgents(r.ruleset, s.target, mine, s.ensemble.seed, i, o.stop);
        done[i] = !extras[i].run.interrupted;
        return extras[i].run;
      },
      s.ensemble, o.stop, o.progress);
  for (size_t i = 0; i < extras.size(); ++i) {
    if (done[i]) completed.push_back({static_cast<uint32_t>(i), std::move(extras[i])});
  }
  return e;
}

}  // namespace

StatusOr<SimEnsemble> RunSimEnsemble(const SimSetup& s, const NamedRuleset& r, const SimEnsembleOptions& o) {
  SimEnsemble res;
  res.name = r.name;
  res.agents = s.agents;
  const auto start = std::chrono::steady_clock::now();
  res.ensemble = s.agents ? RunAgentEnsemble(s, r, o, res.agent_runs)
                          : world::RunEnsemble(r.ruleset, s.target, s.micro, s.ensemble, o.stop, o.progress);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const world::RunResult& run : res.ensemble.runs) {
    if (!run.status.ok()) return run.status.WithPrefix("ruleset " + r.name);
  }
  res.summary = world::Summarize(res.ensemble, s.micro, s.target.size());
  if (s.agents) SummarizeAgents(res);
  return res;
}

}  // namespace flotilla::deploy
