#include "deploy/cli/sim_command.h"

#include "deploy/study/sweep.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "deploy/cli/setup_flags.h"
#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/io/history_io.h"
#include "deploy/report/sim_ensemble.h"
#include "deploy/report/sim_json.h"
#include "deploy/report/sim_recording.h"
#include "deploy/launch/interrupt.h"
#include "deploy/cli/progress_bar.h"
#include "monitor/line_plot.h"
#include "monitor/yield_plot.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {

namespace {

std::string Fixed(double v, int digits = 3) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string DistText(const world::Distribution& d) {
  if (d.count == 0) return "never";
  return "mean " + Fixed(d.mean, 0) + ", 10/50/90 % " + Fixed(d.q10, 0) + " / " + Fixed(d.q50, 0) + " / " +
         Fixed(d.q90, 0) + " (" + std::to_string(d.count) + " runs)";
}

// One ensemble of one ruleset under one setup, with a bar on stderr.
StatusOr<SimEnsemble> RunOne(const SimSetup& s, const NamedRuleset& r, const InterruptWatcher& interrupt,
                             const std::string& label, bool keep_history, bool& interrupted,
                             world::AgentTrace* trace = nullptr) {
  ProgressBar bar(stderr, label);
  SimEnsembleOptions o;
  o.stop = &interrupt.interrupted();
  o.progress = [&bar](int done, int total) { bar.Update(done, total); };
  o.keep_history = keep_history;
  o.trace = trace;
  auto res = RunSimEnsemble(s, r, o);
  if (res.ok()) interrupted |= res->ensemble.interrupted;
  return res;
}

std::string FaultText(const world::AgentFaults& f, int runs) {
  auto per = [runs](uint64_t v) { return Fixed(runs ? static_cast<double>(v) / runs : 0, 2); };
  return "wrong structures " + per(f.wrong_structures) + ", transactions aborted " + per(f.aborted) +
         ", latches released by timeout " + per(f.timeout_releases) + ", stale-label firings " +
         per(f.stale_firings) + ", bonds lost " + per(f.bonds_lost) + ", label resets " + per(f.label_resets) +
         " (per run)";
}

// --sweep: an ensemble for each value, one row (and point) each.
int RunSweep(const SimArgs& a, const SimSetup& s, const InterruptWatcher& interrupt, std::ostream& out,
             std::ostream& err) {
  auto fail = [&](const Status& st) {
    err << "flotilla sim: " << st.message() << "\n";
    return ExitCodeFor(st);
  };
  bool interrupted = false;
  auto sw = ParseSweep(a.sweep);
  if (!sw.ok()) return fail(sw.status());
  std::string csv =
      "ruleset," + sw->key +
      ",runs,reached_max_fraction,final_yield_mean,max_yield_time_mean_s,max_yield_time_q50_s,"
      "wrong_structures_per_run,aborted_per_run,timeout_releases_per_run,stale_firings_per_run,bonds_lost_per_run\n";
  std::vector<monitor::Panel> panels(2);
  panels[0].y_label = "final mean yield";
  panels[1].y_label = "mean time to maximum yield (s)";
  out << "sweep of " << sw->key << " (" << s.ensemble.runs << " runs each)\n";
  for (const NamedRuleset& r : s.rulesets) {
    monitor::Panel::Series ys{r.name, {}}, ts{r.name, {}};
    for (double v : sw->values) {
      if (interrupt.interrupted().load()) break;
      // Each value resolved from the overrides, as `flotilla run --sweep` resolves each run.
      SimOverrides o = a.overrides;
      if (Status st = ApplySweep(*sw, v, o); !st.ok()) return fail(st);
      auto resolved = LoadSimSetup(a.scenario_path, o);
      if (!resolved.ok()) return fail(resolved.status());
      const SimSetup& at = *resolved;
      auto res = RunOne(at, r, interrupt, r.name + " " + sw->key + "=" + Fixed(v, 3), false, interrupted);
      if (!res.ok()) return fail(res.status());
      const world::EnsembleSummary& m = res->summary;
      const double per = m.runs ? 1.0 / m.runs : 0;
      const double final_yield = m.curve.empty() ? 0 : m.curve.back().yield.mean;
      csv += r.name + "," + Fixed(v, 4) + "," + std::to_string(m.runs) + "," + Fixed(m.reached_max_fraction, 4) + "," +
             Fixed(final_yield, 4) + "," + Fixed(res->max_yield_time_s.mean, 2) + "," +
             Fixed(res->max_yield_time_s.q50, 2) + "," + Fixed(res->faults.wrong_structures * per, 4) + "," +
             Fixed(res->faults.aborted * per, 4) + "," + Fixed(res->faults.timeout_releases * per, 4) + "," +
             Fixed(res->faults.stale_firings * per, 4) + "," + Fixed(res->faults.bonds_lost * per, 4) + "\n";
      out << r.name << " " << sw->key << " = " << v << ": final yield " << Fixed(final_yield, 2) << ", reached "
          << Fixed(100 * m.reached_max_fraction, 0) << " %, time to maximum yield "
          << (res->max_yield_time_s.count ? Fixed(res->max_yield_time_s.mean, 0) + " s" : std::string("never"))
          << "\n  " << FaultText(res->faults, m.runs) << "\n";
      ys.points.push_back({v, final_yield});
      if (res->max_yield_time_s.count) ts.points.push_back({v, res->max_yield_time_s.mean});
    }
    panels[0].series.push_back(ys);
    panels[1].series.push_back(ts);
  }
  if (!a.csv_path.empty()) {
    if (Status st = WriteFileAtomically(a.csv_path, csv); !st.ok()) return fail(st);
  }
  if (!a.svg_path.empty()) {
    const std::string title = s.target.name() + ", " + std::to_string(s.micro.modules) + " robots, " +
                              std::to_string(s.ensemble.runs) + " runs per point";
    if (Status st = WriteFileAtomically(a.svg_path, monitor::LinePlotSvg(title, sw->key, panels)); !st.ok()) {
      return fail(st);
    }
  }
  if (interrupted || interrupt.interrupted().load()) {
    err << "flotilla sim: interrupted; the results above cover what finished\n";
    return kExitRunFailed;
  }
  return kExitDone;
}

// The yield curves as CSV.
Status WriteCsv(const std::string& path, const SimSetup& s, const std::vector<SimEnsemble>& results) {
  const bool agents = s.agents;
  std::string csv = std::string("ruleset,step,") + (agents ? "time_s," : "") + "runs,mean,sd,q10,q50,q90\n";
  for (const SimEnsemble& r : results) {
    for (size_t k = 0; k < r.summary.curve.size(); ++k) {
      const world::YieldPoint& p = r.summary.curve[k];
      csv += r.name + "," + std::to_string(p.step) + "," +
             (agents ? Fixed(k < r.sample_time_s.size() ? r.sample_time_s[k] : 0, 2) + "," : std::string()) +
             std::to_string(p.yield.count) + "," + Fixed(p.yield.mean, 4) + "," + Fixed(p.yield.sd, 4) + "," +
             Fixed(p.yield.q10, 2) + "," + Fixed(p.yield.q50, 2) + "," + Fixed(p.yield.q90, 2) + "\n";
    }
  }
  return WriteFileAtomically(path, csv);
}

// The yield curves plotted as SVG.
Status WriteSvg(const std::string& path, const SimSetup& s, const std::vector<SimEnsemble>& results) {
  std::vector<monitor::YieldSeries> series;
  for (const SimEnsemble& r : results) {
    series.push_back({r.name, r.summary.curve});
    // In the tank a step is a physics step: plot against simulated seconds.
    if (s.tank) {
      for (size_t k = 0; k < series.back().curve.size(); ++k) {
        series.back().curve[k].step =
            k < r.sample_time_s.size() ? static_cast<uint64_t>(std::llround(r.sample_time_s[k])) : 0;
      }
    }
  }
  const std::string title = (s.target.name().empty() ? std::string("target") : s.target.name()) + ", " +
                            std::to_string(s.micro.modules) + " modules, " +
                            (s.tank ? std::string("tank") : std::string(world::NameOf(s.micro.mode)) + " mode") + ", " +
                            std::to_string(s.ensemble.runs) + " runs";
  const int max_yield = s.micro.modules / s.target.size();
  const std::string x_label = s.tank ? "simulated time (s)" : "steps (encounters)";
  return WriteFileAtomically(path, monitor::YieldPlotSvg(title, series, max_yield, x_label));
}

// The summary as JSON ("flotilla.sim.v1").
void PrintJson(const SimSetup& s, const std::vector<SimEnsemble>& results, bool interrupted, std::ostream& out) {
  nlohmann::json doc = SimDocumentJson(s, interrupted);
  for (const SimEnsemble& r : results) doc["rulesets"].push_back(SimEnsembleJson(r));
  out << doc.dump(2) << "\n";
}

// The summary as text.
void PrintText(const SimSetup& s, const std::vector<SimEnsemble>& results, std::ostream& out) {
  if (s.tank) {
    const world::TankModel& m = s.agent.tank.model;
    out << "target " << s.target.name() << ": " << s.micro.modules << " robots in the tank (radius "
        << m.tank_radius_m << " m, flow mean " << Fixed(s.agent.tank.flow->MeanSpeed(m.tank_radius_m), 3)
        << " m/s), " << s.tank_config.duration_s << " s per run, step " << Fixed(m.step_s, 4) << " s, link delay mean "
        << s.agent.link.delay.Mean() << " s, seed " << s.ensemble.seed << "\n";
  } else if (s.agents) {
    out << "target " << s.target.name() << ": " << s.micro.modules << " robots (agent level), "
        << s.agent.encounter_rate_hz << " encounters/s, link delay mean " << s.agent.link.delay.Mean() << " s, loss "
        << s.agent.link.loss << ", " << s.micro.steps << " encounters, seed " << s.ensemble.seed << "\n";
  } else {
    out << "target " << s.target.name() << ": " << s.micro.modules << " modules, " << world::NameOf(s.micro.mode)
        << " mode" << (s.micro.sampler == world::MicroSampler::kEvents ? " (rejection-free sampler)" : "") << ", p_rev " << s.micro.p_rev << ", " << s.micro.steps << " steps, seed " << s.ensemble.seed << "\n";
  }
  for (const SimEnsemble& r : results) {
    const world::EnsembleSummary& m = r.summary;
    if (m.runs == 0 || m.curve.empty()) {
      out << r.name << ": no run finished\n";
      continue;
    }
    const world::Distribution& last = m.curve.back().yield;
    out << r.name << ": " << m.runs << " runs in " << Fixed(r.seconds, 2) << " s\n"
        << "  final yield: mean " << Fixed(last.mean, 2) << " of " << m.max_yield << " (sd " << Fixed(last.sd, 2)
        << ", 10/50/90 % " << Fixed(last.q10, 1) << " / " << Fixed(last.q50, 1) << " / " << Fixed(last.q90, 1)
        << ")\n"
        << "  reached the maximum yield: " << Fixed(100 * m.reached_max_fraction, 0) << " % of runs\n";
    if (s.tank) {
      out << "  simulated time to the first target: " << DistText(r.first_target_time_s) << " (s)\n";
    } else {
      out << "  steps to the first target: " << DistText(m.first_target_step) << "\n"
          << "  steps to the maximum yield: " << DistText(m.max_yield_step) << "\n";
    }
    out << "  formation events per run: mean " << Fixed(m.formation_events.mean, 1) << "; unlinks "
        << Fixed(m.unlink_events.mean, 1) << "\n";
    if (r.agents) {
      out << "  simulated time to the maximum yield: "
          << (r.max_yield_time_s.count ? "mean " + Fixed(r.max_yield_time_s.mean, 0) + " s, 10/50/90 % " +
                                             Fixed(r.max_yield_time_s.q10, 0) + " / " + Fixed(r.max_yield_time_s.q50, 0) +
                                             " / " + Fixed(r.max_yield_time_s.q90, 0) + " s"
                                       : std::string("never"))
          << "\n  faults: " << FaultText(r.faults, m.runs) << "\n";
      if (r.faults.numerical_resets) out << "  NUMERICAL RESETS in the tank: " << r.faults.numerical_resets << "\n";
    } else if (m.wrong_structures) {
      out << "  WRONG STRUCTURES formed: " << m.wrong_structures << "\n";
    }
  }
}

}  // namespace

CLI::App* AddSimCommand(CLI::App& app, SimArgs& a) {
  CLI::App* cmd = app.add_subcommand("sim", "Simulate ensembles of the microscopic (well-mixed) model");
  SimOverrides& o = a.overrides;
  cmd->add_option("scenario", a.scenario_path, "Scenario file (.textproto); flags override its fields");
  cmd->add_option("--target", o.target_path, "Target file");
  cmd->add_option("--ruleset", o.ruleset_path, "Ruleset file (from flotilla synth -o)");
  AddSwarmFlags(*cmd, o);
  cmd->add_option("--compare", o.compare, "Compare several algorithms, e.g. rgs,linchpin")->delimiter(',');
  cmd->add_option("--runs", o.runs, "Independent runs (default 100)");
  cmd->add_option("--steps", o.steps, "Encounters per run (default 100000)");
  cmd->add_option("--sample-every", o.sample_every, "Steps between yield samples (default steps/200)");
  cmd->add_option("--mode", o.mode, "Encounter model: pair (default), pw-edge, pw-sweep");
  cmd->add_option("--sampler", o.sampler,
                  "Microscopic encounters: steps (each drawn and tried, default) or events (rejection-free: only "
                  "those that can fire a rule; the same law, other draws for a seed)");
  cmd->add_option("--p-rev", o.p_rev, "Probability of an unlink rule (default 0.01)");
  cmd->add_flag("--reverse-p-rev", o.reverse_p_rev,
                "Micro: reverse updates fire like unlinks, with p_rev, instead of instantly (can strand pieces; docs/deviations.md)");
  cmd->add_option("--threads", o.threads,
                  "Worker threads (default: every core): runs side by side; with fewer runs than threads, a tank "
                  "run's step uses the rest (the numbers for a seed do not change)");
  cmd->add_option("--level", o.level, "micro (the well-mixed model, default) or agents (robot controllers, virtual time)");
  cmd->add_option("--world", o.world, "Agents: where robots meet: well-mixed (default) or tank (the Bullet tank)");
  cmd->add_option("--duration", o.duration_s, "Tank: simulated seconds per run (default 3600)");
  cmd->add_option("--flow", o.flow_path, "Tank: the flow field, a CSV from flotilla flow (default: the scenario's)");
  AddLinkFlags(*cmd, o, "Agents: ");
  cmd->add_option("--history", a.history_path, "Agents: write every run's rule applications (for flotilla check)");
  cmd->add_option("--record", a.record_path,
                  "Agents: record run 0 as MCAP, as a swarm of processes records (flotilla replay, Foxglove)");
  cmd->add_option("--sweep", a.sweep,
                  "Agents: repeat for each value, e.g. link.delay=0,0.1,0.5,1,2 (keys: " + SweepKeys() + ")");
  cmd->add_option("--csv", a.csv_path, "Write the yield curve (mean, sd, 10/50/90 % quantiles) as CSV");
  cmd->add_option("--svg", a.svg_path, "Plot yield against step as SVG");
  cmd->add_option("--format", a.format, "What to print")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  return cmd;
}

namespace {

// In process, interventions change links at the agent level; killing a
// robot's process is the process swarm's (flotilla run).
Status CheckSimInterventions(const SimSetup& s) {
  if (s.agent.interventions.empty()) return Status::Ok();
  if (!s.agents) {
    return Status::InvalidArgument(s.scenario_path + ": the scenario's interventions act on robots' links and "
                                   "processes: the microscopic model has neither (--level agents, or flotilla run)");
  }
  for (const agent::Intervention& x : s.agent.interventions) {
    if (x.kind == agent::Intervention::Kind::kKill) {
      return Status::InvalidArgument(s.scenario_path + ": an intervention kills robots' processes (" + x.Describe() +
                                     "): that is the process swarm's (flotilla run); in process only link changes "
                                     "apply");
    }
  }
  return Status::Ok();
}

}  // namespace

int RunSim(const SimArgs& a, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla sim: " << s.message() << "\n";
    return ExitCodeFor(s);
  };
  auto setup = LoadSimSetup(a.scenario_path, a.overrides);
  if (!setup.ok()) return fail(setup.status());
  const SimSetup& s = *setup;
  for (const std::string& w : s.warnings) err << "flotilla sim: warning: " << w << "\n";
  if (!s.agents && (!a.history_path.empty() || !a.sweep.empty() || !a.record_path.empty())) {
    return fail(Status::InvalidArgument(std::string(!a.sweep.empty() ? "--sweep" : !a.history_path.empty() ? "--history" : "--record") +
                                        " needs the agent level (--level agents)"));
  }
  if (Status st = CheckSimInterventions(s); !st.ok()) return fail(st);
  InterruptWatcher interrupt;
  if (!a.sweep.empty()) return RunSweep(a, s, interrupt, out, err);

  // The ensembles, one a ruleset; the first run of the first is recorded if asked.
  std::unique_ptr<SimRecording> recording;
  if (!a.record_path.empty()) {
    auto r = SimRecording::Create(a.record_path, s);
    if (!r.ok()) return fail(r.status());
    recording = std::move(r).value();
  }
  bool interrupted = false;
  std::vector<SimEnsemble> results;
  for (const NamedRuleset& r : s.rulesets) {
    if (interrupt.interrupted().load()) break;
    spdlog::info("{}: {} runs of {} steps, {} modules", r.name, s.ensemble.runs, s.micro.steps, s.micro.modules);
    auto res = RunOne(s, r, interrupt, r.name, !a.history_path.empty() && results.empty(), interrupted,
                      results.empty() ? recording.get() : nullptr);
    if (!res.ok()) return fail(res.status());
    results.push_back(std::move(res).value());
  }
  if (recording) {
    if (Status st = recording->Close(); !st.ok()) return fail(st);
  }
  if (!a.history_path.empty() && !results.empty()) {
    std::vector<HistoryRun> histories;
    for (AgentRun& run : results.front().agent_runs) histories.push_back({run.index, std::move(run.result.history)});
    if (Status st = WriteHistoryFile(a.history_path, s.ruleset_proto, histories); !st.ok()) {
      return fail(st);
    }
  }
  if (!a.csv_path.empty()) {
    if (Status st = WriteCsv(a.csv_path, s, results); !st.ok()) return fail(st);
  }
  if (!a.svg_path.empty()) {
    if (Status st = WriteSvg(a.svg_path, s, results); !st.ok()) return fail(st);
  }
  if (a.format == "json") {
    PrintJson(s, results, interrupted, out);
  } else {
    PrintText(s, results, out);
    if (recording) out << "recorded run 0 of " << results.front().name << " into " << a.record_path << "\n";
  }
  if (interrupted) {
    err << "flotilla sim: interrupted; the results above cover the runs that finished\n";
    return kExitRunFailed;
  }
  return kExitDone;
}

}  // namespace flotilla::deploy
