#include "deploy/study/study_plan.h"

#include <cctype>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>

#include <google/protobuf/util/message_differencer.h>

#include "deploy/io/exit_code.h"
#include "deploy/io/run_plan.h"
#include "deploy/io/textproto.h"
#include "deploy/study/side_by_side.h"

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

// --jobs: runs side by side need a folder and a domain each, and no
// terminal of their own. A job array's tasks too, on whichever node.
StatusOr<JobsChoice> ChooseJobs(const RunArgs& a, const SimSetup& s, int total_runs) {
  const char* alone = a.dashboard              ? "--dashboard (one page, one run)"
                      : !a.hosts_path.empty()  ? "--hosts (one swarm over the hosts)"
                      : s.swarm.domain_id != 0 ? "a fixed DDS domain (--domain, swarm.domain_id)"
                                               : nullptr;
  if (a.slurm && alone) {
    return Status::InvalidArgument(std::string("--slurm: the runs of a job array cannot share ") + alone +
                                   "; leave it out");
  }
  if (a.jobs > 1 && alone) {
    return Status::InvalidArgument(std::string("--jobs ") + std::to_string(a.jobs) + ": runs side by side cannot share " +
                                   alone + "; give --jobs 1, or leave it out");
  }
  if (alone) return JobsChoice{1, std::string("one at a time with ") + alone};
  if (a.jobs >= 1) return JobsChoice{a.jobs, "--jobs"};
  // A job array's tasks run as the cluster has room; --jobs caps them.
  if (a.slurm) return JobsChoice{total_runs, "as many as the cluster gives"};
  const int processes = (s.agent.modules + s.swarm.robots_per_process - 1) / s.swarm.robots_per_process + 2;
  return DefaultJobs(total_runs, processes);
}

StatusOr<StudyPlan> PlanOf(const RunArgs& a, const SimSetup& s) {
  StudyPlan p;
  if (!a.sweep.empty()) {
    auto sw = ParseSweep(a.sweep);
    if (!sw.ok()) return sw.status();
    p.sweep = *sw;
  }
  p.runs = s.runs_given ? s.ensemble.runs : 1;
  p.dir = StudyDir(a, s);
  p.ruleset = s.rulesets.empty() ? "ruleset" : s.rulesets[0].name;
  p.key = p.sweep.key.empty() ? "value" : p.sweep.key;
  return p;
}

// Whether the run in `dir` is one of another plan (another scenario or
// other flags), which this study must not take for its own.
Status SamePlan(const RunArgs& r, const fs::path& dir) {
  const fs::path plan_path = dir / "plan.textproto";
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
  return Status::Ok();
}

// What an earlier study (or a job array's task) left in a run's folder. A
// run is kept when it ended (its summary written, not interrupted) under
// the plan this study gives it; the lease, the run's id and whether it was
// watched or recorded do not change what was run.
StatusOr<std::optional<RunFigures>> KeptRun(const RunArgs& r, const fs::path& dir, Unended unended) {
  if (!fs::exists(dir)) return std::optional<RunFigures>();
  if (fs::exists(dir / "plan.textproto")) {
    if (Status st = SamePlan(r, dir); !st.ok()) return st;
    std::ifstream in(dir / "summary.json");
    const nlohmann::json sum = nlohmann::json::parse(in, nullptr, false);
    if (sum.is_object() && sum.contains("exit_code") && sum["exit_code"].is_number_integer() &&
        sum["exit_code"].get<int>() != kExitInterrupted) {
      return std::optional<RunFigures>(FiguresOfRunDir(dir, sum["exit_code"].get<int>()));
    }
  }
  // Started and cut short (or never planned): this study's own, run again.
  if (unended == Unended::kClear) {
    std::error_code ec;
    fs::remove_all(dir, ec);
    if (ec) return Status::Unavailable("cannot clear " + dir.string() + " to run it again: " + ec.message());
  }
  return std::optional<RunFigures>();
}

}  // namespace

StatusOr<StudyPlan> PlanStudy(const RunArgs& a, const SimSetup& s) {
  auto p = PlanOf(a, s);
  if (!p.ok()) return p.status();
  if (fs::exists(p->dir / "study.json") && !a.resume) {
    return Status::FailedPrecondition(p->dir.string() + " already holds a study: give another --out, or --resume to "
                                                        "keep its runs and run the rest");
  }
  auto jobs = ChooseJobs(a, s, p->runs * static_cast<int>(p->sweep.values.size()));
  if (!jobs.ok()) return jobs.status();
  // Side by side, a value's runs at once; a job array holds all the values'.
  p->jobs = a.slurm ? jobs->jobs : std::min(jobs->jobs, p->runs);
  p->jobs_why = jobs->why;
  return p;
}

Status MakeStudyDir(const StudyPlan& p) {
  std::error_code ec;
  fs::create_directories(p.dir, ec);
  if (ec) return Status::Unavailable("cannot create " + p.dir.string() + ": " + ec.message());
  return Status::Ok();
}

StatusOr<StudyPlan> PlanOfStudy(const RunArgs& a, const SimSetup& s) {
  if (a.out_dir.empty()) return Status::InvalidArgument("a task of a study's job array needs its study's --out");
  auto p = PlanOf(a, s);
  if (!p.ok()) return p.status();
  if (!fs::is_directory(p->dir)) return Status::NotFound(p->dir.string() + ": no such study folder");
  return p;
}

StatusOr<SimOverrides> OverridesAt(const RunArgs& a, const SimSetup& s, const StudyPlan& p, size_t vi, int j) {
  SimOverrides o = a.overrides;
  o.runs = 1;
  o.seed = s.ensemble.seed + static_cast<uint64_t>(j);
  if (!p.sweep.key.empty()) {
    if (Status st = ApplySweep(p.sweep, p.sweep.values[vi], o); !st.ok()) return st;
  }
  return o;
}

std::string ValueText(const StudyPlan& p, size_t vi) {
  return p.sweep.key.empty() ? std::string("all") : p.sweep.key + " = " + Fixed(p.sweep.values[vi], 4);
}

StatusOr<std::vector<PlannedRun>> PlanRuns(const RunArgs& a, const SimSetup& s, const StudyPlan& p, size_t vi,
                                           Unended look) {
  std::vector<PlannedRun> runs;
  for (int j = 0; j < p.runs; ++j) {
    PlannedRun run;
    run.args = a;
    run.args.sweep.clear();
    auto o = OverridesAt(a, s, p, vi, j);
    if (!o.ok()) return o.status();
    run.args.overrides = *o;
    run.folder = p.sweep.key.empty() ? "run-" + std::to_string(j)
                                     : "value-" + std::to_string(vi) + "/run-" + std::to_string(j);
    run.dir = p.dir / run.folder;
    run.args.out_dir = run.dir.string();
    run.args.format = "text";
    if (look != Unended::kIgnore) {
      auto k = KeptRun(run.args, run.dir, look);
      if (!k.ok()) return k.status();
      run.kept = std::move(k).value();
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
      << " (" << Fixed(f.wall_s, 0) << " s wall" << (run.kept ? ", " + run.kept_from : std::string()) << ")\n"
      << std::flush;
}

}  // namespace flotilla::deploy
