#include "deploy/report/swarm_json.h"

#include "world/yield_stats.h"

namespace flotilla::deploy {

namespace {

nlohmann::json Percentiles(std::vector<double> v) {
  nlohmann::json j;
  j["count"] = v.size();
  if (v.empty()) return j;
  j["p50"] = world::Quantile(v, 0.5);
  j["p90"] = world::Quantile(v, 0.9);
  j["p99"] = world::Quantile(v, 0.99);
  j["max"] = world::Quantile(v, 1.0);
  return j;
}

}  // namespace

nlohmann::json WorldReportJson(const world::WorldReport& r) {
  nlohmann::json j;
  j["end"] = world::WorldEndName(r.end);
  j["discovery_wall_s"] = r.discovery_wall_s;
  j["wall_s"] = r.wall_s;
  j["sim_s"] = r.sim_s;
  j["first_target_time_s"] = r.first_target_time_s;
  j["max_yield_time_s"] = r.max_yield_time_s;
  j["final_yield"] = r.final_yield;
  j["max_yield"] = r.max_yield;
  j["target_yield"] = r.target_yield;
  j["target_lowered"] = r.target_lowered;
  j["encounters"] = r.encounters;
  j["contacts"] = r.contacts;
  j["links"] = r.links;
  j["unlinks"] = r.unlinks;
  j["relayed"] = r.relayed;
  j["faults"] = {{"wrong_structures", r.wrong_structures},
                 {"bonds_lost", r.bonds_lost},
                 {"label_resets", r.label_resets},
                 {"timeout_releases", r.timeout_releases},
                 {"stale_firings", r.stale_firings}};
  j["halves"] = r.halves;
  j["applications"] = r.history.applications.size();
  j["dead_robots"] = r.dead;
  j["killed_robots"] = r.killed;
  j["released_on_death"] = r.released_on_death;
  j["events_redelivered"] = r.events_redelivered;
  j["revived_robots"] = r.revived;
  j["restarted_processes"] = r.restarts;
  j["undiscovered_robots"] = r.undiscovered;
  nlohmann::json interventions = nlohmann::json::array();
  for (const world::AppliedIntervention& x : r.history.interventions) {
    interventions.push_back({{"t", x.t}, {"index", x.index}, {"what", x.what.Describe()}});
  }
  j["interventions"] = interventions;  // as they happened, in time order
  if (!r.conflict.empty()) j["conflict"] = r.conflict;
  if (r.rounds.rounds > 0) {
    const double n = static_cast<double>(r.rounds.rounds);
    j["virtual_time"] = {{"rounds", r.rounds.rounds},
                         {"processes_per_round", static_cast<double>(r.rounds.processes) / n},
                         {"events_per_round", static_cast<double>(r.rounds.events) / n},
                         {"wall_us_per_round", r.rounds.wall_s / n * 1e6},
                         {"wall_in_rounds_s", r.rounds.wall_s}};
  }
  j["rejected"] = r.rejected;
  nlohmann::json samples = nlohmann::json::array();
  for (size_t i = 0; i < r.sample_time_s.size(); ++i) samples.push_back({r.sample_time_s[i], r.sample_yield[i]});
  j["yield_samples"] = samples;  // [simulated s, yield]
  return j;
}

nlohmann::json HostStatsJson(const agent::HostStats& s, int host, int first_robot, int robots) {
  nlohmann::json j;
  j["host"] = host;
  j["first_robot"] = first_robot;
  j["robots"] = robots;
  j["discovered_after_s"] = s.discovered_after_s;
  j["messages"] = {{"sent", s.messages_sent},
                   {"delivered", s.messages_delivered},
                   {"dropped", s.messages_dropped},
                   {"relayed", s.relayed},
                   {"early", s.early},
                   {"handoffs", s.handoffs},
                   {"measured", s.hop_samples_seen},
                   {"late", s.late_hops}};
  j["contacts"] = s.contacts;
  j["releases"] = s.releases;
  j["halves"] = s.halves;
  j["hop_excess_wall_s"] = Percentiles(s.hop_excess_s);
  j["delay_error_sim_s"] = Percentiles(s.delay_error_s);
  j["bus_hop_wall_s"] = Percentiles(s.bus_hop_s);
  // The samples themselves (a uniform subset), so that a run's figures pool over hosts.
  j["hop_excess_samples_s"] = s.hop_excess_s;
  j["delay_error_samples_s"] = s.delay_error_s;
  j["bus_hop_samples_s"] = s.bus_hop_s;
  const agent::ControllerCounters& c = s.counters;
  j["controller"] = {{"offers", c.offers},       {"committed", c.committed},
                     {"aborted", c.aborted},     {"no_rule", c.no_rule},
                     {"busy_rejects", c.busy_rejects}, {"timeout_releases", c.timeout_releases},
                     {"lost_latches", c.lost_latches}, {"lock_failed", c.lock_failed}};
  j["rejected"] = s.rejected;
  return j;
}

}  // namespace flotilla::deploy
