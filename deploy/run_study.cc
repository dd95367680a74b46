#include "deploy/run_study.h"

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "deploy/atomic_file.h"
#include "deploy/exit_code.h"
#include "deploy/sweep.h"
#include "monitor/line_plot.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;

std::string Num(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

fs::path StudyDir(const RunArgs& a, const SimSetup& s) {
  if (!a.out_dir.empty()) return fs::absolute(a.out_dir);
  std::string name = s.name.empty() ? fs::path(a.scenario_path).stem().string() : s.name;
  for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
  char stamp[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&t));
  return fs::absolute(fs::path("runs") / (name + "-study-" + stamp));
}

// One run's figures, from its summary.json (absent when it wrote none).
struct RunFigures {
  int exit_code = -1;
  double final_yield = 0, max_yield_time_s = -1, wall_s = 0, delay_error_p99_s = -1;
  double wrong = 0, aborted = 0, timeout_releases = 0, stale = 0, bonds_lost = 0;
  nlohmann::json row;  // for study.json
};

RunFigures ReadFigures(const fs::path& run_dir, int code) {
  RunFigures f;
  f.exit_code = code;
  std::ifstream in(run_dir / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  f.row = {{"run_dir", run_dir.string()}, {"exit_code", code}};
  if (!s.is_object() || !s.contains("world") || !s["world"].is_object()) return f;
  const nlohmann::json& w = s["world"];
  const nlohmann::json& faults = w.value("faults", nlohmann::json::object());
  f.final_yield = w.value("final_yield", 0.0);
  // The time to the run's target yield (the maximum unless given): when it
  // reached it, it stopped.
  f.max_yield_time_s = code == kExitDone ? w.value("sim_s", -1.0) : -1.0;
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
  f.row["target_yield_time_s"] = f.max_yield_time_s;
  f.row["wall_s"] = f.wall_s;
  f.row["faults"] = faults;
  f.row["aborted"] = f.aborted;
  f.row["delay_error_p99_s"] = f.delay_error_p99_s;
  return f;
}

// What one value's runs give, in the columns of `flotilla sim --sweep`.
struct ValueSummary {
  int runs = 0;
  double reached = 0, final_yield = 0, time_mean = 0, time_q50 = 0, wrong = 0, aborted = 0, timeout_releases = 0,
         stale = 0, bonds_lost = 0, delay_error_p99 = 0, wall = 0;
  int timed = 0;
};

ValueSummary Summarize(const std::vector<RunFigures>& runs) {
  ValueSummary v;
  std::vector<double> times, errors;
  for (const RunFigures& r : runs) {
    ++v.runs;
    v.reached += r.exit_code == kExitDone;
    v.final_yield += r.final_yield;
    v.wrong += r.wrong;
    v.aborted += r.aborted;
    v.timeout_releases += r.timeout_releases;
    v.stale += r.stale;
    v.bonds_lost += r.bonds_lost;
    v.wall += r.wall_s;
    if (r.max_yield_time_s >= 0) times.push_back(r.max_yield_time_s);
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

}  // namespace

bool IsStudy(const RunArgs& a, const SimSetup& s) {
  return !a.sweep.empty() || (s.runs_given && s.ensemble.runs > 1);
}

int RunStudy(const RunArgs& a, const SimSetup& s, std::ostream& stdout_, std::ostream& err) {
  // JSON on stdout is only JSON: the progress goes nowhere then.
  std::ostringstream quiet;
  std::ostream& out = a.format == "json" ? quiet : stdout_;
  auto fail = [&](const Status& st) {
    err << "flotilla run: " << st.message() << "\n";
    return ExitCodeFor(st);
  };
  Sweep sweep{"", {0}};
  if (!a.sweep.empty()) {
    auto sw = ParseSweep(a.sweep);
    if (!sw.ok()) return fail(sw.status());
    sweep = *sw;
  }
  const int n = s.runs_given ? s.ensemble.runs : 1;
  const fs::path study = StudyDir(a, s);
  std::error_code ec;
  if (fs::exists(study / "study.json")) return fail(Status::FailedPrecondition(study.string() + " already holds a study"));
  fs::create_directories(study, ec);
  if (ec) return fail(Status::Unavailable("cannot create " + study.string() + ": " + ec.message()));
  const std::string ruleset = s.rulesets.empty() ? "ruleset" : s.rulesets[0].name;
  const std::string key = sweep.key.empty() ? "value" : sweep.key;
  out << "flotilla run: a study of " << n << " run" << (n == 1 ? "" : "s")
      << (sweep.key.empty() ? std::string() : " at each of " + std::to_string(sweep.values.size()) + " values of " +
                                                   sweep.key)
      << ", one after another, in " << study.string() << "\n"
      << std::flush;

  std::string csv = "ruleset," + key +
                    ",runs,reached_target_fraction,final_yield_mean,target_yield_time_mean_s,target_yield_time_q50_s,"
                    "wrong_structures_per_run,aborted_per_run,timeout_releases_per_run,stale_firings_per_run,"
                    "bonds_lost_per_run,delay_error_p99_s_median,wall_s_mean\n";
  nlohmann::json values = nlohmann::json::array();
  std::vector<monitor::Panel> panels(2);
  panels[0].y_label = "final mean yield";
  panels[1].y_label = "mean time to the target yield (s)";
  monitor::Panel::Series ys{ruleset + " (processes)", {}}, ts{ruleset + " (processes)", {}};
  int code = kExitDone;
  bool interrupted = false;
  for (size_t vi = 0; vi < sweep.values.size() && !interrupted; ++vi) {
    const double v = sweep.values[vi];
    std::vector<RunFigures> figures;
    for (int j = 0; j < n && !interrupted; ++j) {
      RunArgs r = a;
      r.sweep.clear();
      r.overrides.runs = 1;
      r.overrides.seed = s.ensemble.seed + static_cast<uint64_t>(j);
      if (!sweep.key.empty()) {
        if (Status st = ApplySweep(sweep, v, r.overrides); !st.ok()) return fail(st);
      }
      const fs::path dir = sweep.key.empty() ? study / ("run-" + std::to_string(j))
                                             : study / ("value-" + std::to_string(vi)) / ("run-" + std::to_string(j));
      r.out_dir = dir.string();
      r.format = "text";
      std::ostringstream report;
      const int rc = RunRun(r, report, err);
      if (fs::exists(dir)) (void)WriteFileAtomically((dir / "report.txt").string(), report.str());
      figures.push_back(ReadFigures(dir, rc));
      out << "  " << (sweep.key.empty() ? std::string() : sweep.key + " = " + Num(v, 4) + ", ") << "run " << j + 1
          << "/" << n << ": exit " << rc << ", yield " << Num(figures.back().final_yield, 0) << ", "
          << (figures.back().max_yield_time_s >= 0 ? "target at " + Num(figures.back().max_yield_time_s, 0) + " s"
                                                   : std::string("target not reached"))
          << " (" << Num(figures.back().wall_s, 0) << " s wall)\n"
          << std::flush;
      if (rc == kExitInterrupted) interrupted = true;
      if (rc != kExitDone && code == kExitDone) code = rc;
    }
    const ValueSummary m = Summarize(figures);
    csv += ruleset + "," + (sweep.key.empty() ? std::string() : Num(v, 4)) + "," + std::to_string(m.runs) + "," +
           Num(m.reached, 4) + "," + Num(m.final_yield, 4) + "," + Num(m.time_mean, 2) + "," + Num(m.time_q50, 2) +
           "," + Num(m.wrong, 4) + "," + Num(m.aborted, 4) + "," + Num(m.timeout_releases, 4) + "," + Num(m.stale, 4) +
           "," + Num(m.bonds_lost, 4) + "," + Num(m.delay_error_p99, 4) + "," + Num(m.wall, 1) + "\n";
    nlohmann::json runs = nlohmann::json::array();
    for (const RunFigures& f : figures) runs.push_back(f.row);
    nlohmann::json entry = {{"summary", ToJson(m)}, {"runs", runs}};
    if (!sweep.key.empty()) entry["value"] = v;
    values.push_back(entry);
    ys.points.push_back({v, m.final_yield});
    if (m.timed) ts.points.push_back({v, m.time_mean});
    out << "  " << (sweep.key.empty() ? std::string("all") : sweep.key + " = " + Num(v, 4)) << ": " << m.runs
        << " runs, target reached in " << Num(100 * m.reached, 0) << " %, final yield " << Num(m.final_yield, 2)
        << ", time to the target " << (m.timed ? Num(m.time_mean, 0) + " s" : std::string("never"))
        << ", wrong structures " << Num(m.wrong, 2) << " per run\n";
  }
  panels[0].series.push_back(ys);
  panels[1].series.push_back(ts);

  const nlohmann::json j = {{"format", "flotilla.run-study.v1"},
                            {"scenario", a.scenario_path},
                            {"sweep", sweep.key},
                            {"runs_per_value", n},
                            {"ruleset", ruleset},
                            {"interrupted", interrupted},
                            {"values", values}};
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"study.csv", csv},
                                   {"study.json", j.dump(2) + "\n"}}) {
    if (Status st = WriteFileAtomically((study / name).string(), text); !st.ok()) return fail(st);
  }
  if (!sweep.key.empty()) {
    const std::string title = s.target.name() + ", " + std::to_string(s.agent.modules) + " robots as processes, " +
                              std::to_string(n) + " runs per point";
    if (Status st = WriteFileAtomically((study / "study.svg").string(), monitor::LinePlotSvg(title, sweep.key, panels));
        !st.ok()) {
      return fail(st);
    }
  }
  if (a.format == "json") stdout_ << j.dump(2) << "\n";
  out << "flotilla run: study " << (interrupted ? "interrupted" : "done") << "; " << (study / "study.csv").string()
      << (sweep.key.empty() ? "" : ", study.svg") << ", study.json\n";
  return interrupted ? kExitInterrupted : code;
}

}  // namespace flotilla::deploy
