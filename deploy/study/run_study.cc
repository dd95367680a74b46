#include "deploy/study/run_study.h"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <tuple>

#include <google/protobuf/util/message_differencer.h>

#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/interrupt.h"
#include "deploy/io/run_plan.h"
#include "deploy/launch/run_once.h"
#include "deploy/study/study_agents.h"
#include "deploy/study/side_by_side.h"
#include "deploy/study/study_figures.h"
#include "deploy/study/sweep.h"
#include "deploy/io/textproto.h"
#include "monitor/line_plot.h"
#include "world/yield_stats.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;


fs::path StudyDir(const RunArgs& a, const SimSetup& s) {
  if (!a.out_dir.empty()) return fs::absolute(a.out_dir);
  std::string name = s.name.empty() ? fs::path(a.scenario_path).stem().string() : s.name;
  for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
  char stamp[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&t));
  return fs::absolute(fs::path("runs") / (name + "-study-" + stamp));
}

// What a study is: its values, its runs per value, its folder.
struct Plan {
  Sweep sweep{"", {0}};  // no sweep: one value
  int runs = 1;
  fs::path dir;
  std::string ruleset, key;
  int jobs = 1;             // runs at once (--jobs; default DefaultJobs)
  std::string jobs_why;     // what set that number
};

// --jobs: runs side by side need a folder and a domain each, and no
// terminal of their own.
StatusOr<JobsChoice> ChooseJobs(const RunArgs& a, const SimSetup& s, int total_runs) {
  const char* alone = a.dashboard              ? "--dashboard (one page, one run)"
                      : !a.hosts_path.empty()  ? "--hosts (one swarm over the hosts)"
                      : s.swarm.domain_id != 0 ? "a fixed DDS domain (--domain, swarm.domain_id)"
                                               : nullptr;
  if (a.jobs > 1 && alone) {
    return Status::InvalidArgument(std::string("--jobs ") + std::to_string(a.jobs) + ": runs side by side cannot share " +
                                   alone + "; give --jobs 1, or leave it out");
  }
  if (alone) return JobsChoice{1, std::string("one at a time with ") + alone};
  if (a.jobs >= 1) return JobsChoice{a.jobs, "--jobs"};
  const int processes = (s.agent.modules + s.swarm.robots_per_process - 1) / s.swarm.robots_per_process + 2;
  return DefaultJobs(total_runs, processes);
}

StatusOr<Plan> PlanStudy(const RunArgs& a, const SimSetup& s) {
  Plan p;
  if (!a.sweep.empty()) {
    auto sw = ParseSweep(a.sweep);
    if (!sw.ok()) return sw.status();
    p.sweep = *sw;
  }
  p.runs = s.runs_given ? s.ensemble.runs : 1;
  p.dir = StudyDir(a, s);
  p.ruleset = s.rulesets.empty() ? "ruleset" : s.rulesets[0].name;
  p.key = p.sweep.key.empty() ? "value" : p.sweep.key;
  if (fs::exists(p.dir / "study.json") && !a.resume) {
    return Status::FailedPrecondition(p.dir.string() + " already holds a study: give another --out, or --resume to "
                                                       "keep its runs and run the rest");
  }
  auto jobs = ChooseJobs(a, s, p.runs * static_cast<int>(p.sweep.values.size()));
  if (!jobs.ok()) return jobs.status();
  p.jobs = std::min(jobs->jobs, p.runs);
  p.jobs_why = jobs->why;
  std::error_code ec;
  fs::create_directories(p.dir, ec);
  if (ec) return Status::Unavailable("cannot create " + p.dir.string() + ": " + ec.message());
  return p;
}

// The command line of one value (and one run): the sweep's value and the
// run's seed set as overrides, so that each run resolves its setup as a
// single `flotilla run` would.
StatusOr<SimOverrides> OverridesAt(const RunArgs& a, const SimSetup& s, const Plan& p, size_t vi, int j) {
  SimOverrides o = a.overrides;
  o.runs = 1;
  o.seed = s.ensemble.seed + static_cast<uint64_t>(j);
  if (!p.sweep.key.empty()) {
    if (Status st = ApplySweep(p.sweep, p.sweep.values[vi], o); !st.ok()) return st;
  }
  return o;
}

std::string ValueText(const Plan& p, size_t vi) {
  return p.sweep.key.empty() ? std::string("all") : p.sweep.key + " = " + Fixed(p.sweep.values[vi], 4);
}

void PrintValue(const Plan& p, size_t vi, const char* level, const ValueSummary& m, std::ostream& out) {
  out << "  " << ValueText(p, vi) << " (" << level << "): " << m.runs << " runs, target reached in "
      << Fixed(100 * m.reached, 0) << " %, final yield " << Fixed(m.final_yield, 2) << ", time to the target "
      << (m.timed ? Fixed(m.time_mean, 0) + " s" : std::string("never")) << ", wrong structures " << Fixed(m.wrong, 2)
      << " per run\n";
}

// --resume: what an earlier study left in a run's folder. A run is kept
// when it ended (its summary written, not interrupted) under the plan this
// study gives it; the lease, the run's id and whether it was watched or
// recorded do not change what was run.
struct Kept {
  std::optional<RunFigures> figures;  // none: run it (again)
};

StatusOr<Kept> KeptRun(const RunArgs& r, const fs::path& dir) {
  Kept k;
  if (!fs::exists(dir)) return k;
  const fs::path plan_path = dir / "plan.textproto", summary_path = dir / "summary.json";
  if (fs::exists(plan_path)) {
    auto setup = LoadSimSetup(r.scenario_path, r.overrides);
    if (!setup.ok()) return setup.status();
    auto old = LoadTextproto<pb::RunPlan>(plan_path.string());
    if (!old.ok()) return old.status();
    pb::RunPlan was = old->message, now = MakeRunPlan(*setup, 0, 0, dir.string());
    for (pb::RunPlan* plan : {&was, &now}) {
      plan->clear_run_id();
      plan->clear_domain_id();
      plan->clear_observers();
    }
    if (!google::protobuf::util::MessageDifferencer::Equals(was, now)) {
      return Status::FailedPrecondition(plan_path.string() +
                                        ": a run of another plan (another scenario or other flags): give another --out");
    }
    std::ifstream in(summary_path);
    const nlohmann::json sum = nlohmann::json::parse(in, nullptr, false);
    if (sum.is_object() && sum.contains("exit_code") && sum["exit_code"].is_number_integer() &&
        sum["exit_code"].get<int>() != kExitInterrupted) {
      k.figures = FiguresOfRunDir(dir, sum["exit_code"].get<int>());
      return k;
    }
  }
  // Started and cut short (or never planned): this study's own, run again.
  std::error_code ec;
  fs::remove_all(dir, ec);
  if (ec) return Status::Unavailable("cannot clear " + dir.string() + " to run it again: " + ec.message());
  return k;
}

// The process swarms of one value: one after another in this process, or
// side by side in child processes (--jobs, deploy/study/side_by_side.h).
struct ValueRuns {
  std::vector<RunFigures> figures;
  int code = kExitDone;  // the first run's that did not reach its target
  bool interrupted = false;
};

// One run of a value as the study plans it: its command line, its folder,
// what an earlier study left of it (--resume).
struct PlannedRun {
  RunArgs args;
  fs::path dir;
  std::optional<RunFigures> kept;
  std::string which;  // "  value = 0.5, run 2/10"
};

StatusOr<std::vector<PlannedRun>> PlanRuns(const RunArgs& a, const SimSetup& s, const Plan& p, size_t vi) {
  std::vector<PlannedRun> runs;
  for (int j = 0; j < p.runs; ++j) {
    PlannedRun run;
    run.args = a;
    run.args.sweep.clear();
    auto o = OverridesAt(a, s, p, vi, j);
    if (!o.ok()) return o.status();
    run.args.overrides = *o;
    run.dir = p.sweep.key.empty() ? p.dir / ("run-" + std::to_string(j))
                                  : p.dir / ("value-" + std::to_string(vi)) / ("run-" + std::to_string(j));
    run.args.out_dir = run.dir.string();
    run.args.format = "text";
    if (a.resume) {
      auto k = KeptRun(run.args, run.dir);
      if (!k.ok()) return k.status();
      run.kept = std::move(k->figures);
    }
    run.which = "  " + (p.sweep.key.empty() ? std::string() : ValueText(p, vi) + ", ") + "run " +
                std::to_string(j + 1) + "/" + std::to_string(p.runs);
    runs.push_back(std::move(run));
  }
  return runs;
}

void PrintRun(const PlannedRun& run, int code, const RunFigures& f, std::ostream& out) {
  out << run.which << ": exit " << code << ", yield " << Fixed(f.final_yield, 0) << ", "
      << (f.target_yield_time_s >= 0 ? "target at " + Fixed(f.target_yield_time_s, 0) + " s"
                                     : std::string("target not reached"))
      << " (" << Fixed(f.wall_s, 0) << " s wall" << (run.kept ? ", kept from the earlier study" : "") << ")\n"
      << std::flush;
}

StatusOr<ValueRuns> RunInTurn(std::vector<PlannedRun>& runs, std::ostream& out, std::ostream& err) {
  ValueRuns v;
  for (PlannedRun& run : runs) {
    RunOutcome rc;
    if (run.kept) {
      rc.code = run.kept->exit_code;
      v.figures.push_back(*run.kept);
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
      v.figures.push_back(FiguresOfRunDir(run.dir, rc.code));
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
    v.figures.push_back(runs[i].kept ? *runs[i].kept : FiguresOfRunDir(runs[i].dir, code));
    if (code != kExitDone && v.code == kExitDone) v.code = code;
  }
  return v;
}

StatusOr<ValueRuns> RunProcesses(const RunArgs& a, const SimSetup& s, const Plan& p, size_t vi, std::ostream& out,
                                 std::ostream& err) {
  auto runs = PlanRuns(a, s, p, vi);
  if (!runs.ok()) return runs.status();
  if (p.jobs <= 1) return RunInTurn(*runs, out, err);
  return RunJobs(*runs, p.jobs, out);
}

// --compare-agents: the same value's setup, resolved as its process runs
// resolve it, run by the agent level in process. (Ctrl-C is watched here
// only: each process run watches it while it runs.)
struct AgentRuns {
  std::vector<RunFigures> figures;
  bool interrupted = false;
};

StatusOr<AgentRuns> RunAgentLevel(const RunArgs& a, const SimSetup& s, const Plan& p, size_t vi) {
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
nlohmann::json Agreement(const Plan& p, size_t vi, const std::vector<RunFigures>& processes,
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

void AddValue(const Plan& p, size_t vi, const std::vector<RunFigures>& processes,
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

Status WriteStudy(const RunArgs& a, const SimSetup& s, const Plan& p, bool interrupted, Outputs& w,
                  nlohmann::json& j) {
  j = {{"format", "flotilla.run-study.v1"},
       {"scenario", a.scenario_path},
       {"sweep", p.sweep.key},
       {"runs_per_value", p.runs},
       {"ruleset", p.ruleset},
       {"compare_agents", a.compare_agents},
       {"interrupted", interrupted},
       {"values", w.values}};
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
  auto plan = PlanStudy(a, s);
  if (!plan.ok()) return fail(plan.status());
  const Plan& p = *plan;
  out << "flotilla run: a study of " << p.runs << " run" << (p.runs == 1 ? "" : "s")
      << (p.sweep.key.empty() ? std::string()
                              : " at each of " + std::to_string(p.sweep.values.size()) + " values of " + p.sweep.key)
      << (p.jobs <= 1 ? ", one after another" : ", " + std::to_string(p.jobs) + " side by side") << " ("
      << p.jobs_why << "), in " << p.dir.string() << (a.compare_agents ? ", beside the agent level" : "") << "\n"
      << std::flush;

  Outputs w;
  w.csv = StudyCsvHeader(p.key);
  w.processes_yield.name = w.processes_time.name = p.ruleset + " (processes)";
  w.agents_yield.name = w.agents_time.name = p.ruleset + " (agent level)";
  int code = kExitDone;
  bool interrupted = false;
  for (size_t vi = 0; vi < p.sweep.values.size() && !interrupted; ++vi) {
    auto runs = RunProcesses(a, s, p, vi, out, err);
    if (!runs.ok()) return fail(runs.status());
    interrupted = runs->interrupted;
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
  out << "flotilla run: study " << (interrupted ? "interrupted" : "done") << "; " << (p.dir / "study.csv").string()
      << ", study.svg, study.json\n";
  return interrupted ? kExitInterrupted : code;
}

}  // namespace flotilla::deploy
