#include "deploy/sim_command.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "deploy/atomic_file.h"
#include "deploy/exit_code.h"
#include "deploy/interrupt.h"
#include "deploy/progress_bar.h"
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

nlohmann::json DistJson(const world::Distribution& d) {
  return {{"count", d.count}, {"mean", d.mean}, {"sd", d.sd}, {"q10", d.q10}, {"q50", d.q50}, {"q90", d.q90}};
}

struct Result {
  std::string name;
  world::EnsembleSummary summary;
  double seconds = 0;
};

}  // namespace

CLI::App* AddSimCommand(CLI::App& app, SimArgs& a) {
  CLI::App* cmd = app.add_subcommand("sim", "Simulate ensembles of the microscopic (well-mixed) model");
  SimOverrides& o = a.overrides;
  cmd->add_option("scenario", a.scenario_path, "Scenario file (.textproto); flags override its fields");
  cmd->add_option("--target", o.target_path, "Target file");
  cmd->add_option("--ruleset", o.ruleset_path, "Ruleset file (from flotilla synth -o)");
  cmd->add_option("--algo", o.algorithm, "Synthesize with this algorithm (singleton, linchpin, gs, rgs)");
  cmd->add_option("--compare", o.compare, "Compare several algorithms, e.g. rgs,linchpin")->delimiter(',');
  cmd->add_option("--smax", o.smax, "S_max for gs and rgs (default 2)");
  cmd->add_option("--modules", o.modules, "Modules in the swarm (default 24)");
  cmd->add_option("--runs", o.runs, "Independent runs (default 100)");
  cmd->add_option("--steps", o.steps, "Encounters per run (default 100000)");
  cmd->add_option("--sample-every", o.sample_every, "Steps between yield samples (default steps/200)");
  cmd->add_option("--mode", o.mode, "Encounter model: pair (default), pw-edge, pw-sweep");
  cmd->add_option("--p-rev", o.p_rev, "Probability of an unlink rule (default 0.01)");
  cmd->add_option("--seed", o.seed, "Seed: the same seed gives the same results, whatever --threads");
  cmd->add_option("--threads", o.threads, "Worker threads (default: every core)");
  cmd->add_option("--csv", a.csv_path, "Write the yield curve (mean, sd, 10/50/90 % quantiles) as CSV");
  cmd->add_option("--svg", a.svg_path, "Plot yield against step as SVG");
  cmd->add_option("--format", a.format, "What to print")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  return cmd;
}

int RunSim(const SimArgs& a, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla sim: " << s.message() << "\n";
    return ExitCodeFor(s);
  };
  auto setup = LoadSimSetup(a.scenario_path, a.overrides);
  if (!setup.ok()) return fail(setup.status());
  const SimSetup& s = *setup;

  InterruptWatcher interrupt;
  std::vector<Result> results;
  bool interrupted = false;
  for (const NamedRuleset& r : s.rulesets) {
    if (interrupt.interrupted().load()) break;
    spdlog::info("{}: {} runs of {} steps, {} modules", r.name, s.ensemble.runs, s.micro.steps, s.micro.modules);
    const auto start = std::chrono::steady_clock::now();
    world::Ensemble e;
    {
      ProgressBar bar(stderr, r.name);
      e = world::RunEnsemble(r.ruleset, s.target, s.micro, s.ensemble, &interrupt.interrupted(),
                             [&bar](int done, int total) { bar.Update(done, total); });
    }
    for (const world::RunResult& run : e.runs) {
      if (!run.status.ok()) return fail(run.status.WithPrefix("ruleset " + r.name));
    }
    interrupted |= e.interrupted;
    results.push_back({r.name, world::Summarize(e, s.micro, s.target.size()),
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()});
  }

  if (!a.csv_path.empty()) {
    std::string csv = "ruleset,step,runs,mean,sd,q10,q50,q90\n";
    for (const Result& r : results) {
      for (const world::YieldPoint& p : r.summary.curve) {
        csv += r.name + "," + std::to_string(p.step) + "," + std::to_string(p.yield.count) + "," +
               Fixed(p.yield.mean, 4) + "," + Fixed(p.yield.sd, 4) + "," + Fixed(p.yield.q10, 2) + "," +
               Fixed(p.yield.q50, 2) + "," + Fixed(p.yield.q90, 2) + "\n";
      }
    }
    if (Status st = WriteFileAtomically(a.csv_path, csv); !st.ok()) return fail(st);
  }
  if (!a.svg_path.empty()) {
    std::vector<monitor::YieldSeries> series;
    for (const Result& r : results) series.push_back({r.name, r.summary.curve});
    const std::string title = (s.target.name().empty() ? std::string("target") : s.target.name()) + ", " +
                              std::to_string(s.micro.modules) + " modules, " + std::string(world::NameOf(s.micro.mode)) +
                              " mode, " + std::to_string(s.ensemble.runs) + " runs";
    const int max_yield = s.micro.modules / s.target.size();
    if (Status st = WriteFileAtomically(a.svg_path, monitor::YieldPlotSvg(title, series, max_yield)); !st.ok()) {
      return fail(st);
    }
  }

  if (a.format == "json") {
    nlohmann::json doc = {{"format", "flotilla.sim.v1"},
                          {"target", s.target.name()},
                          {"modules", s.micro.modules},
                          {"mode", world::NameOf(s.micro.mode)},
                          {"p_rev", s.micro.p_rev},
                          {"steps", s.micro.steps},
                          {"seed", s.ensemble.seed},
                          {"interrupted", interrupted},
                          {"rulesets", nlohmann::json::array()}};
    for (const Result& r : results) {
      nlohmann::json curve = nlohmann::json::array();
      for (const world::YieldPoint& p : r.summary.curve) curve.push_back({{"step", p.step}, {"yield", DistJson(p.yield)}});
      doc["rulesets"].push_back({{"name", r.name},
                                 {"runs", r.summary.runs},
                                 {"max_yield", r.summary.max_yield},
                                 {"reached_max_fraction", r.summary.reached_max_fraction},
                                 {"first_target_step", DistJson(r.summary.first_target_step)},
                                 {"max_yield_step", DistJson(r.summary.max_yield_step)},
                                 {"formation_events", DistJson(r.summary.formation_events)},
                                 {"unlink_events", DistJson(r.summary.unlink_events)},
                                 {"wrong_structures", r.summary.wrong_structures},
                                 {"seconds", r.seconds},
                                 {"curve", std::move(curve)}});
    }
    out << doc.dump(2) << "\n";
  } else {
    out << "target " << s.target.name() << ": " << s.micro.modules << " modules, " << world::NameOf(s.micro.mode)
        << " mode, p_rev " << s.micro.p_rev << ", " << s.micro.steps << " steps, seed " << s.ensemble.seed << "\n";
    for (const Result& r : results) {
      const world::EnsembleSummary& m = r.summary;
      const world::Distribution& last = m.curve.back().yield;
      out << r.name << ": " << m.runs << " runs in " << Fixed(r.seconds, 2) << " s\n"
          << "  final yield: mean " << Fixed(last.mean, 2) << " of " << m.max_yield << " (sd " << Fixed(last.sd, 2)
          << ", 10/50/90 % " << Fixed(last.q10, 1) << " / " << Fixed(last.q50, 1) << " / " << Fixed(last.q90, 1)
          << ")\n"
          << "  reached the maximum yield: " << Fixed(100 * m.reached_max_fraction, 0) << " % of runs\n"
          << "  steps to the first target: " << DistText(m.first_target_step) << "\n"
          << "  steps to the maximum yield: " << DistText(m.max_yield_step) << "\n"
          << "  formation events per run: mean " << Fixed(m.formation_events.mean, 1) << "; unlinks "
          << Fixed(m.unlink_events.mean, 1) << "\n";
      if (m.wrong_structures) out << "  WRONG STRUCTURES formed: " << m.wrong_structures << "\n";
    }
  }
  if (interrupted) {
    err << "flotilla sim: interrupted; the results above cover the runs that finished\n";
    return kExitRunFailed;
  }
  return kExitDone;
}

}  // namespace flotilla::deploy
