#include "deploy/report/sim_json.h"

namespace flotilla::deploy {

nlohmann::json DistributionJson(const world::Distribution& d) {
  return {{"count", d.count}, {"mean", d.mean}, {"sd", d.sd}, {"q10", d.q10}, {"q50", d.q50}, {"q90", d.q90}};
}

nlohmann::json SimDocumentJson(const SimSetup& s, bool interrupted) {
  return {{"format", "flotilla.sim.v1"},
          {"level", s.agents ? "agents" : "micro"},
          {"world", s.tank ? "tank" : "well-mixed"},
          {"target", s.target.name()},
          {"modules", s.micro.modules},
          {"mode", world::NameOf(s.micro.mode)},
          {"sampler", world::NameOf(s.micro.sampler)},
          {"p_rev", s.micro.p_rev},
          {"steps", s.micro.steps},
          {"seed", s.ensemble.seed},
          {"interrupted", interrupted},
          {"rulesets", nlohmann::json::array()}};
}

nlohmann::json EnsembleJson(const std::string& name, const world::EnsembleSummary& m, double seconds) {
  nlohmann::json curve = nlohmann::json::array();
  for (const world::YieldPoint& p : m.curve) curve.push_back({{"step", p.step}, {"yield", DistributionJson(p.yield)}});
  return {{"name", name},
          {"runs", m.runs},
          {"max_yield", m.max_yield},
          {"reached_max_fraction", m.reached_max_fraction},
          {"first_target_step", DistributionJson(m.first_target_step)},
          {"max_yield_step", DistributionJson(m.max_yield_step)},
          {"formation_events", DistributionJson(m.formation_events)},
          {"unlink_events", DistributionJson(m.unlink_events)},
          {"wrong_structures", m.wrong_structures},
          {"seconds", seconds},
          {"curve", std::move(curve)}};
}

nlohmann::json SimEnsembleJson(const SimEnsemble& e) {
  nlohmann::json j = EnsembleJson(e.name, e.summary, e.seconds);
  if (!e.agents) return j;
  j["max_yield_time_s"] = DistributionJson(e.max_yield_time_s);
  j["first_target_time_s"] = DistributionJson(e.first_target_time_s);
  j["sample_time_s"] = e.sample_time_s;
  j["faults"] = {{"wrong_structures", e.faults.wrong_structures},
                 {"aborted", e.faults.aborted},
                 {"timeout_releases", e.faults.timeout_releases},
                 {"lost_latches", e.faults.lost_latches},
                 {"stale_firings", e.faults.stale_firings},
                 {"bonds_lost", e.faults.bonds_lost},
                 {"label_resets", e.faults.label_resets},
                 {"messages", e.faults.messages}};
  return j;
}

}  // namespace flotilla::deploy
