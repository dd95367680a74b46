#include "deploy/study/study_figures.h"

#include <cstdio>
#include <fstream>

#include "deploy/io/exit_code.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

RunFigures FiguresOfRunDir(const std::filesystem::path& run_dir, int code) {
  RunFigures f;
  f.exit_code = code;
  f.reached = code == kExitDone;
  std::ifstream in(run_dir / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  f.row = {{"run_dir", run_dir.string()}, {"exit_code", code}};
  if (!s.is_object() || !s.contains("world") || !s["world"].is_object()) return f;
  const nlohmann::json& w = s["world"];
  const nlohmann::json& faults = w.value("faults", nlohmann::json::object());
  f.final_yield = w.value("final_yield", 0.0);
  // The time to the run's target yield (the maximum unless given): when it
  // reached it, it stopped.
  f.target_yield_time_s = f.reached ? w.value("sim_s", -1.0) : -1.0;
  f.wall_s = s.value("wall_s", 0.0);
  f.wrong = faults.value("wrong_structures", 0.0);
  f.timeout_releases = faults.value("timeout_releases", 0.0);
  f.stale = faults.value("stale_firings", 0.0);
  f.bonds_lost = faults.value("bonds_lost", 0.0);
  if (s.contains("agents") && s["agents"].contains("controller")) {
    f.aborted = s["agents"]["controller"].value("aborted", 0.0);
  }
  if (s.contains("link") && s["link"].contains("delay_error_sim_s")) {
    f.delay_error_p99_s = s["link"]["delay_error_sim_s"].value("p99", -1.0);
  }
  f.row["final_yield"] = f.final_yield;
  f.row["target_yield_time_s"] = f.target_yield_time_s;
  f.row["wall_s"] = f.wall_s;
  f.row["faults"] = faults;
  f.row["aborted"] = f.aborted;
  f.row["delay_error_p99_s"] = f.delay_error_p99_s;
  return f;
}

ValueSummary Summarize(const std::vector<RunFigures>& runs) {
  ValueSummary v;
  std::vector<double> times, errors;
  for (const RunFigures& r : runs) {
    ++v.runs;
    v.reached += r.reached;
    v.final_yield += r.final_yield;
    v.wrong += r.wrong;
    v.aborted += r.aborted;
    v.timeout_releases += r.timeout_releases;
    v.stale += r.stale;
    v.bonds_lost += r.bonds_lost;
    v.wall += r.wall_s;
    if (r.target_yield_time_s >= 0) times.push_back(r.target_yield_time_s);
    if (r.delay_error_p99_s >= 0) errors.push_back(r.delay_error_p99_s);
  }
  const double per = v.runs ? 1.0 / v.runs : 0;
  for (double* x : {&v.reached, &v.final_yield, &v.wrong, &v.aborted, &v.timeout_releases, &v.stale, &v.bonds_lost,
                    &v.wall}) {
    *x *= per;
  }
  v.timed = static_cast<int>(times.size());
  if (!times.empty()) {
    for (double t : times) v.time_mean += t / static_cast<double>(times.size());
    v.time_q50 = world::Quantile(times, 0.5);
  }
  if (!errors.empty()) v.delay_error_p99 = world::Quantile(errors, 0.5);
  return v;
}

nlohmann::json ToJson(const ValueSummary& v) {
  return {{"runs", v.runs},
          {"reached_target_fraction", v.reached},
          {"final_yield_mean", v.final_yield},
          {"target_yield_time_mean_s", v.time_mean},
          {"target_yield_time_q50_s", v.time_q50},
          {"wrong_structures_per_run", v.wrong},
          {"aborted_per_run", v.aborted},
          {"timeout_releases_per_run", v.timeout_releases},
          {"stale_firings_per_run", v.stale},
          {"bonds_lost_per_run", v.bonds_lost},
          {"delay_error_p99_s_median", v.delay_error_p99},
          {"wall_s_mean", v.wall}};
}

std::string StudyCsvHeader(const std::string& key) {
  return "ruleset,level," + key +
         ",runs,reached_target_fraction,final_yield_mean,target_yield_time_mean_s,target_yield_time_q50_s,"
         "wrong_structures_per_run,aborted_per_run,timeout_releases_per_run,stale_firings_per_run,"
         "bonds_lost_per_run,delay_error_p99_s_median,wall_s_mean\n";
}

std::string StudyCsvRow(const std::string& ruleset, const std::string& level, const std::string& value,
                        const ValueSummary& m) {
  return ruleset + "," + level + "," + value + "," + std::to_string(m.runs) + "," + Fixed(m.reached, 4) + "," +
         Fixed(m.final_yield, 4) + "," + Fixed(m.time_mean, 2) + "," + Fixed(m.time_q50, 2) + "," + Fixed(m.wrong, 4) + "," +
         Fixed(m.aborted, 4) + "," + Fixed(m.timeout_releases, 4) + "," + Fixed(m.stale, 4) + "," + Fixed(m.bonds_lost, 4) +
         "," + Fixed(m.delay_error_p99, 4) + "," + Fixed(m.wall, 1) + "\n";
}

}  // namespace flotilla::deploy
