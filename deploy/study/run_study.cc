#include "deploy/study/run_study.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <tuple>

#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/interrupt.h"
#include "deploy/launch/run_once.h"
#include "deploy/study/study_agents.h"
#include "deploy/study/side_by_side.h"
#include "deploy/study/slurm_study.h"
#include "deploy/study/study_figures.h"
#include "deploy/study/study_plan.h"
#include "deploy/study/sweep.h"
#include "monitor/line_plot.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;


void PrintValue(const StudyPlan& p, size_t vi, const char* level, const ValueSummary& m, std::ostream& out) {
  out << "  " << ValueText(p, vi) << " (" << level << "): " << m.runs << " runs, target reached in "
      << Fixed(100 * m.reached, 0) << " %, final yield " << Fixed(m.final_yield, 2) << ", time to the target "
      << (m.timed ? Fixed(m.time_mean, 0) + " s" : std::string("never")) << ", wrong structures " << Fixed(m.wrong, 2)
      << " per run\n";
}

// A run's figures with its folder in study.json's row, so that a reader
// finds the run (a job array's table leaves out the runs that did not end).
RunFigures Named(RunFigures f, const PlannedRun& run) {
  f.row["folder"] = run.folder;
  return f;
}

// The process swarms of one value: one after another in this process, or
// side by side in child processes (--jobs, deploy/study/side_by_side.h).
struct ValueRuns {
  std::vector<RunFigures> figures;
  int code = kExitDone;  // the first run's that did not reach its target
  bool interrupted = false;
};

StatusOr<ValueRuns> RunInTurn(std::vector<PlannedRun>& runs, std::ostream& out, std::ostream& err) {
  ValueRuns v;
  for (PlannedRun& run : runs) {
    RunOutcome rc;
    if (run.kept) {
      rc.code = run.kept->exit_code;
      v.figures.push_back(Named(*run.kept, run));
    } else {
      auto setup = LoadRunSetup(run.args);
      if (!setup.ok()) return setup.status();
      std::ostringstream report;
      rc = RunOnce(run.args, *setup, report, err);
      if (fs::exists(run.dir)) (void)WriteFileAtomically((run.dir / "report.txt").string(), report.str());
      if (rc.code == kExitInterrupted) {
        // Cut short: no part of the study (--resume runs it again).
        out << run.which << ": interrupted, not counted\n" << std::flush;
        v.interrupted = true;
        break;
      }
      v.figures.push_back(Named(FiguresOfRunDir(run.dir, rc.code), run));
    }
    PrintRun(run, rc.code, v.figures.back(), out);
    // Ctrl-C while a kept-open dashboard closed: the run counts, the study stops.
    if (rc.interrupted) v.interrupted = true;
    if (rc.code != kExitDone && v.code == kExitDone) v.code = rc.code;
    if (v.interrupted) break;
  }
  return v;
}

// The runs not kept, `jobs` at a time; the figures in the runs' order
// whatever order they end in, up to the first one cut short.
StatusOr<ValueRuns> RunJobs(std::vector<PlannedRun>& runs, int jobs, std::ostream& out) {
  std::vector<StudyTask> tasks;
  std::vector<size_t> of_task;
  for (size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].kept) {
      PrintRun(runs[i], runs[i].kept->exit_code, *runs[i].kept, out);
      continue;
    }
    auto setup = LoadRunSetup(runs[i].args);
    if (!setup.ok()) return setup.status();
    tasks.push_back({runs[i].args, std::move(setup).value(), runs[i].dir});
    of_task.push_back(i);
  }
  std::vector<std::optional<TaskEnd>> ends(runs.size());
  ValueRuns v;
  v.interrupted = RunSideBySide(tasks, jobs, [&](size_t t, const TaskEnd& e) {
    const PlannedRun& run = runs[of_task[t]];
    ends[of_task[t]] = e;
    if (e.code == kExitInterrupted) {
      out << run.which << ": interrupted, not counted\n" << std::flush;
    } else {
      PrintRun(run, e.code, FiguresOfRunDir(run.dir, e.code), out);
    }
  });
  for (size_t i = 0; i < runs.size(); ++i) {
    const int code = runs[i].kept ? runs[i].kept->exit_code : ends[i] ? ends[i]->code : kExitInterrupted;
    if (code == kExitInterrupted) {
      v.interrupted = true;
      break;
    }
    v.figures.push_back(Named(runs[i].kept ? *runs[i].kept : FiguresOfRunDir(runs[i].dir, code), runs[i]));
    if (code != kExitDone && v.code == kExitDone) v.code = code;
  }
  return v;
}

StatusOr<ValueRuns> RunProcesses(const RunArgs& a, const SimSetup& s, const StudyPlan& p, size_t vi, std::ostream& out,
                                 std::ostream& err) {
  auto runs = PlanRuns(a, s, p, vi, a.resume ? Unended::kClear : Unended::kIgnore);
  if (!runs.ok()) return runs.status();
  if (p.jobs <= 1) return RunInTurn(*runs, out, err);
  return RunJobs(*runs, p.jobs, out);
}

// After a job array: the value's runs as their tasks left them. A run that
// did not end (its task failed, or was cancelled) is said and left out of
// the table; --resume runs it again.
StatusOr<ValueRuns> GatherArray(const RunArgs& a, const SimSetup& s, const StudyPlan& p, size_t vi,
                                std::vector<std::string>& missing, std::ostream& out) {
  auto runs = PlanRuns(a, s, p, vi, Unended::kKeep);
  if (!runs.ok()) return runs.status();
  ValueRuns v;
  for (PlannedRun& run : *runs) {
    if (!run.kept) {
      out << run.which << ": did not end (its folder " << run.folder
          << ", its task's output in slurm/); --resume runs it again\n"
          << std::flush;
      missing.push_back(run.folder);
      if (v.code == kExitDone) v.code = kExitSwarmFailed;
      continue;
    }
    run.kept_from = "from its folder";
    PrintRun(run, run.kept->exit_code, *run.kept, out);
    v.figures.push_back(Named(*run.kept, run));
    if (run.kept->exit_code != kExitDone && v.code == kExitDone) v.code = run.kept->exit_code;
  }
  return v;
}

// --compare-agents: the same value's setup, resolved as its process runs
// resolve it, run by the agent level in process. (Ctrl-C is watched here
// only: each process run watches it while it runs.)
struct AgentRuns {
  std::vector<RunFigures> figures;
  bool interrupted = false;
};

StatusOr<AgentRuns> RunAgentLevel(const RunArgs& a, const SimSetup& s, const StudyPlan& p, size_t vi) {
  auto o = OverridesAt(a, s, p, vi, 0);
  if (!o.ok()) return o.status();
  auto at = LoadSimSetup(a.scenario_path, *o);
  if (!at.ok()) return at.status();
  const InterruptWatcher interrupt;
  AgentRuns r;
  r.figures = AgentLevelFigures(*at, p.runs, &interrupt.interrupted());
  r.interrupted = interrupt.interrupted().load();
  return r;
}

// Whether the two levels' times to the target are one distribution: the
// two-sample Kolmogorov-Smirnov test over the runs that reached it (a
// process run does not replay its agent-level twin event for event, so
// agreement is in distribution; docs/swarm.md "Virtual time").
nlohmann::json Agreement(const StudyPlan& p, size_t vi, const std::vector<RunFigures>& processes,
                         const std::vector<RunFigures>& agents, std::ostream& out) {
  auto times = [](const std::vector<RunFigures>& runs) {
    std::vector<double> t;
    for (const RunFigures& f : runs) {
      if (f.target_yield_time_s >= 0) t.push_back(f.target_yield_time_s);
    }
    return t;
  };
  const std::vector<double> a = times(processes), b = times(agents);
  nlohmann::json j = {{"statistic", "time to the target yield (runs that reached it)"},
                      {"processes_timed", a.size()},
                      {"agents_timed", b.size()}};
  out << "  " << ValueText(p, vi) << ": the levels' times to the target, ";
  if (a.size() < 2 || b.size() < 2) {
    j["ks_d"] = j["ks_p"] = nullptr;
    out << "too few runs reached it to compare\n";
    return j;
  }
  const world::KsResult ks = world::KolmogorovSmirnov(a, b);
  j["ks_d"] = ks.d;
  j["ks_p"] = ks.p_value;
  out << "Kolmogorov-Smirnov D " << Fixed(ks.d, 3) << ", p " << Fixed(ks.p_value, 3) << " (" << a.size() << " and "
      << b.size() << " runs)" << (ks.p_value < 0.01 ? ": they differ (p < 0.01)" : "") << "\n";
  return j;
}

// study.csv, study.json and study.svg as they fill in, value by value.
struct Outputs {
  std::string csv;
  nlohmann::json values = nlohmann::json::array();
  std::vector<monitor::Panel> panels = std::vector<monitor::Panel>(2);
  monitor::Panel::Series processes_yield, processes_time, agents_yield, agents_time;
  std::vector<monitor::Panel::Series> reached;  // no sweep: each level's runs at the target over time
  std::vector<std::string> missing;             // a job array's runs that did not end (their folders)
};

// The fraction of `runs` at their target by each simulated time, as a step
// curve (the empirical distribution of the time to the target; it tops
// out at the fraction that reached it).
monitor::Panel::Series ReachedOverTime(const std::string& name, const std::vector<RunFigures>& runs) {
  std::vector<double> t;
  for (const RunFigures& f : runs) {
    if (f.target_yield_time_s >= 0) t.push_back(f.target_yield_time_s);
  }
  std::sort(t.begin(), t.end());
  monitor::Panel::Series s{name, {{0, 0}}, false};
  const double n = static_cast<double>(std::max<size_t>(1, runs.size()));
  for (size_t i = 0; i < t.size(); ++i) {
    s.points.push_back({t[i], static_cast<double>(i) / n});
    s.points.push_back({t[i], static_cast<double>(i + 1) / n});
  }
  return s;
}

void AddValue(const StudyPlan& p, size_t vi, const std::vector<RunFigures>& processes,
              const std::vector<RunFigures>* agents, Outputs& w, std::ostream& out) {
  const double v = p.sweep.values[vi];
  const std::string value = p.sweep.key.empty() ? std::string() : Fixed(v, 4);
  nlohmann::json entry;
  if (!p.sweep.key.empty()) entry["value"] = v;
  auto add = [&](const char* level, const std::vector<RunFigures>& figures, monitor::Panel::Series& ys,
                 monitor::Panel::Series& ts) {
    const ValueSummary m = Summarize(figures);
    w.csv += StudyCsvRow(p.ruleset, level, value, m);
    nlohmann::json runs = nlohmann::json::array();
    for (const RunFigures& f : figures) runs.push_back(f.row);
    ys.points.push_back({v, m.final_yield});
    if (m.timed) ts.points.push_back({v, m.time_mean});
    PrintValue(p, vi, level, m, out);
    if (p.sweep.key.empty()) w.reached.push_back(ReachedOverTime(ys.name, figures));
    return std::pair{ToJson(m), runs};
  };
  std::tie(entry["summary"], entry["runs"]) = add("processes", processes, w.processes_yield, w.processes_time);
  if (agents) {
    auto [summary, runs] = add("agents", *agents, w.agents_yield, w.agents_time);
    entry["agents"] = {{"summary", summary}, {"runs", runs}};
    entry["agreement"] = Agreement(p, vi, processes, *agents, out);
  }
  w.values.push_back(entry);
}

Status WriteStudy(const RunArgs& a, const SimSetup& s, const StudyPlan& p, bool interrupted, Outputs& w,
                  nlohmann::json& j) {
  j = {{"format", "flotilla.run-study.v1"},
       {"scenario", a.scenario_path},
       {"sweep", p.sweep.key},
       {"runs_per_value", p.runs},
       {"ruleset", p.ruleset},
       {"compare_agents", a.compare_agents},
       {"interrupted", interrupted},
       {"values", w.values}};
  if (a.slurm) j["slurm"] = {{"job", SavedArrayJob(p.dir)}, {"missing_runs", w.missing}};
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"study.csv", w.csv},
                                   {"study.json", j.dump(2) + "\n"}}) {
    if (Status st = WriteFileAtomically((p.dir / name).string(), text); !st.ok()) return st;
  }
  const std::string title = s.target.name() + ", " + std::to_string(s.agent.modules) + " robots as processes, " +
                            std::to_string(p.runs) + (p.sweep.key.empty() ? " runs" : " runs per point");
  if (p.sweep.key.empty()) {
    // One setting: how the runs' times to the target spread.
    monitor::Panel reached{"runs at the target yield (fraction)", w.reached};
    return WriteFileAtomically((p.dir / "study.svg").string(),
                               monitor::LinePlotSvg(title, "simulated time (s)", {reached}));
  }
  w.panels[0].y_label = "final mean yield";
  w.panels[1].y_label = "mean time to the target yield (s)";
  w.panels[0].series.push_back(w.processes_yield);
  w.panels[1].series.push_back(w.processes_time);
  if (a.compare_agents) {
    w.panels[0].series.push_back(w.agents_yield);
    w.panels[1].series.push_back(w.agents_time);
  }
  return WriteFileAtomically((p.dir / "study.svg").string(), monitor::LinePlotSvg(title, p.sweep.key, w.panels));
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
  if (a.slurm_task >= 0) return RunArrayTask(a, s, stdout_, err);
  auto plan = PlanStudy(a, s);
  if (!plan.ok()) return fail(plan.status());
  if (a.slurm) {
    if (Status st = CheckSlurmHere(); !st.ok()) return fail(st);
  }
  if (Status st = MakeStudyDir(*plan); !st.ok()) return fail(st);
  const StudyPlan& p = *plan;
  out << "flotilla run: a study of " << p.runs << " run" << (p.runs == 1 ? "" : "s")
      << (p.sweep.key.empty() ? std::string()
                              : " at each of " + std::to_string(p.sweep.values.size()) + " values of " + p.sweep.key)
      << (a.slurm         ? ", as a Slurm job array"
          : p.jobs <= 1 ? ", one after another"
                        : ", " + std::to_string(p.jobs) + " side by side")
      << " ("
      << p.jobs_why << "), in " << p.dir.string() << (a.compare_agents ? ", beside the agent level" : "") << "\n"
      << std::flush;

  Outputs w;
  w.csv = StudyCsvHeader(p.key);
  w.processes_yield.name = w.processes_time.name = p.ruleset + " (processes)";
  w.agents_yield.name = w.agents_time.name = p.ruleset + " (agent level)";
  int code = kExitDone;
  bool interrupted = false;
  if (a.slurm) {
    auto array = RunArray(a, s, p, out);
    if (!array.ok()) return fail(array.status());
    if (array->detached) return kExitInterrupted;
  }
  for (size_t vi = 0; vi < p.sweep.values.size() && !interrupted; ++vi) {
    auto runs = a.slurm ? GatherArray(a, s, p, vi, w.missing, out) : RunProcesses(a, s, p, vi, out, err);
    if (!runs.ok()) return fail(runs.status());
    interrupted = runs->interrupted;
    if (a.slurm && code == kExitDone) code = runs->code;  // a value none of whose runs ended counts too
    if (runs->figures.empty() && a.slurm) continue;
    if (runs->figures.empty()) break;  // interrupted before any of its runs ended
    if (code == kExitDone) code = runs->code;
    std::optional<std::vector<RunFigures>> agents;
    if (a.compare_agents && !interrupted) {
      auto at = RunAgentLevel(a, s, p, vi);
      if (!at.ok()) return fail(at.status());
      agents = std::move(at->figures);
      interrupted = at->interrupted;
    }
    AddValue(p, vi, runs->figures, agents ? &*agents : nullptr, w, out);
  }
  nlohmann::json j;
  if (Status st = WriteStudy(a, s, p, interrupted, w, j); !st.ok()) return fail(st);
  if (a.format == "json") stdout_ << j.dump(2) << "\n";
  const std::string missing = w.missing.empty() ? std::string()
                              : " (" + std::to_string(w.missing.size()) + " run" + (w.missing.size() == 1 ? "" : "s") +
                                    " did not end: --resume runs them)";
  out << "flotilla run: study " << (interrupted ? "interrupted" : missing.empty() ? "done" : "incomplete") << missing
      << "; " << (p.dir / "study.csv").string() << ", study.svg, study.json\n";
  return interrupted ? kExitInterrupted : code;
}

}  // namespace flotilla::deploy
