#include "deploy/study/slurm_study.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/capture.h"
#include "deploy/launch/interrupt.h"
#include "deploy/launch/program_dir.h"
#include "deploy/launch/run_once.h"
#include "deploy/study/slurm_array.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;

constexpr auto kPoll = std::chrono::seconds(2);
constexpr int kSqueueFailuresAllowed = 30;  // a minute of a controller that does not answer

fs::path JobFile(const fs::path& study_dir) { return ArrayDir(study_dir) / "job.txt"; }


// The tasks of `job` Slurm still holds (pending or running), by state;
// none once the array has ended.
struct JobState {
  std::map<std::string, int> tasks;  // "RUNNING" -> 3
  int live() const {
    int n = 0;
    for (const auto& [state, count] : tasks) n += count;
    return n;
  }
};

StatusOr<JobState> QueryJob(const std::string& job) {
  auto q = Capture({"squeue", "--noheader", "--array", "--jobs=" + job, "--format=%T"});
  if (!q.ok()) return Status::Unavailable("squeue: " + q.status().message() + " (is this a Slurm login node?)");
  JobState st;
  // Slurm forgets a job some minutes after it ended: then it is no longer known.
  if (q->code != 0 && q->err.find("Invalid job id") != std::string::npos) return st;
  if (q->code != 0) return Status::Unavailable("squeue --jobs=" + job + " failed: " + q->err);
  std::istringstream lines(q->out);
  for (std::string state; lines >> state;) ++st.tasks[state];
  return st;
}

std::string Described(const JobState& st, size_t tasks) {
  std::ostringstream s;
  s << tasks - std::min<size_t>(tasks, static_cast<size_t>(st.live())) << " of " << tasks << " tasks ended";
  for (const auto& [state, count] : st.tasks) {
    std::string name = state;
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    s << ", " << count << " " << name;
  }
  return s.str();
}

// Waits until Slurm holds no task of `job`, saying how many ended as that
// changes; false when Ctrl-C came first.
StatusOr<bool> Wait(const std::string& job, size_t tasks, std::ostream& out) {
  const InterruptWatcher interrupt;
  std::string said;
  int failures = 0;
  while (!interrupt.interrupted()) {
    auto st = QueryJob(job);
    if (!st.ok()) {
      if (++failures > kSqueueFailuresAllowed) return st.status();
    } else {
      failures = 0;
      if (st->live() == 0) return true;
      if (const std::string now = Described(*st, tasks); now != said) {
        out << "  job " << job << ": " << now << "\n" << std::flush;
        said = now;
      }
    }
    for (auto until = std::chrono::steady_clock::now() + kPoll;
         std::chrono::steady_clock::now() < until && !interrupt.interrupted();) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  return false;
}

StatusOr<std::string> Submit(const fs::path& script) {
  auto r = Capture({"sbatch", "--parsable", script.string()});
  if (!r.ok()) return Status::Unavailable("sbatch: " + r.status().message() + " (is this a Slurm login node?)");
  if (r->code != 0) return Status::Unavailable("sbatch " + script.string() + " failed: " + r->err);
  // --parsable: "JOBID" or "JOBID;CLUSTER".
  std::string job = r->out.substr(0, r->out.find_first_of(";\n"));
  if (job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
    return Status::Unavailable("sbatch said \"" + r->out + "\", not a job id");
  }
  return job;
}

// The runs of every value that have not ended, numbered as the array's tasks.
StatusOr<std::vector<ArrayTask>> UnendedRuns(const RunArgs& a, const SimSetup& s, const StudyPlan& p) {
  std::vector<ArrayTask> tasks;
  for (size_t vi = 0; vi < p.sweep.values.size(); ++vi) {
    auto runs = PlanRuns(a, s, p, vi, a.resume ? Unended::kClear : Unended::kIgnore);
    if (!runs.ok()) return runs.status();
    for (size_t j = 0; j < runs->size(); ++j) {
      if ((*runs)[j].kept) continue;
      tasks.push_back({static_cast<int>(tasks.size()), vi, static_cast<int>(j), (*runs)[j].folder});
    }
  }
  return tasks;
}

ArrayJob JobOf(const RunArgs& a, const SimSetup& s, const StudyPlan& p, std::vector<ArrayTask> tasks) {
  ArrayJob job;
  job.study_dir = p.dir;
  job.name = "flotilla-" + p.dir.filename().string();
  job.tasks = std::move(tasks);
  job.command = TaskCommand(ProgramDir() / "flotilla", a.command_line, p.dir);
  job.work_dir = fs::current_path();
  job.at_once = a.jobs > 0 ? a.jobs : 0;
  // Virtual time is exact on one core; real time needs its processes to
  // get the processor when their messages come.
  job.cpus_per_task = s.swarm.virtual_time ? 1 : 2;
  job.sbatch_options = a.sbatch_options;
  return job;
}

// --resume: a job of this study that Slurm still runs is waited for, not
// submitted again; without --resume it must not be run twice into one folder.
StatusOr<bool> WaitForEarlierJob(const RunArgs& a, const StudyPlan& p, std::ostream& out) {
  const std::string earlier = SavedArrayJob(p.dir);
  if (earlier.empty()) return true;
  auto st = QueryJob(earlier);
  if (!st.ok()) return st.status();
  if (st->live() == 0) return true;
  if (!a.resume) {
    return Status::FailedPrecondition(p.dir.string() + ": its job " + earlier +
                                      " still runs; --resume waits for it and gathers the study (scancel " + earlier +
                                      " stops it)");
  }
  out << "flotilla run: the study's job " << earlier << " still runs; waiting for it\n" << std::flush;
  return Wait(earlier, std::max(CountArrayTasks(p.dir), static_cast<size_t>(st->live())), out);
}

std::string HostName() {
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  return host;
}

void SayDetached(const std::string& job, std::ostream& out) {
  out << "flotilla run: job " << job << " goes on without this command; the same command with --resume waits "
      << "for it and gathers the study (scancel " << job << " stops it)\n"
      << std::flush;
}

}  // namespace

Status CheckSlurmHere() {
  // sbatch --version reads the cluster's configuration: it fails where
  // there is no cluster to reach.
  auto v = Capture({"sbatch", "--version"});
  const char* cure = "; run the study from a Slurm cluster's login node, or without --slurm";
  if (!v.ok()) return Status::FailedPrecondition("--slurm: no sbatch on PATH (" + v.status().message() + ")" + cure);
  if (v->code != 0) {
    return Status::FailedPrecondition("--slurm: sbatch finds no cluster here (" + v->err.substr(0, v->err.find('\n')) +
                                      ")" + cure);
  }
  return Status::Ok();
}

std::string SavedArrayJob(const fs::path& study_dir) {
  std::ifstream in(JobFile(study_dir));
  std::string job;
  in >> job;
  return job;
}

StatusOr<ArrayOutcome> RunArray(const RunArgs& a, const SimSetup& s, const StudyPlan& p, std::ostream& out) {
  ArrayOutcome r;
  auto waited = WaitForEarlierJob(a, p, out);
  if (!waited.ok()) return waited.status();
  if (!*waited) {
    r.detached = true;
    SayDetached(SavedArrayJob(p.dir), out);
    return r;
  }
  auto tasks = UnendedRuns(a, s, p);
  if (!tasks.ok()) return tasks.status();
  if (tasks->empty()) {
    out << "flotilla run: every run of the study has ended; gathering it\n" << std::flush;
    return r;
  }
  const ArrayJob job = JobOf(a, s, p, std::move(tasks).value());
  if (Status st = WriteArray(job); !st.ok()) return st;
  auto id = Submit(ArrayScript(p.dir));
  if (!id.ok()) return id.status();
  r.job = *id;
  if (Status st = WriteFileAtomically(JobFile(p.dir).string(), r.job + "\n"); !st.ok()) return st;
  out << "flotilla run: submitted job " << r.job << ", an array of " << job.tasks.size() << " task"
      << (job.tasks.size() == 1 ? "" : "s") << " (" << ArrayScript(p.dir).string() << "); waiting for it\n"
      << std::flush;
  auto ended = Wait(r.job, job.tasks.size(), out);
  if (!ended.ok()) return ended.status();
  if (!*ended) {
    r.detached = true;
    SayDetached(r.job, out);
  }
  return r;
}

int RunArrayTask(const RunArgs& a, const SimSetup& s, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& st) {
    err << "flotilla run: task " << a.slurm_task << ": " << st.message() << "\n";
    return ExitCodeFor(st);
  };
  auto p = PlanOfStudy(a, s);
  if (!p.ok()) return fail(p.status());
  auto task = ReadArrayTask(p->dir, a.slurm_task);
  if (!task.ok()) return fail(task.status());
  if (task->value >= p->sweep.values.size() || task->run >= p->runs) {
    return fail(Status::InvalidArgument(ArrayTaskList(p->dir).string() + ": task " + std::to_string(a.slurm_task) +
                                        " names a run this study does not have (value " +
                                        std::to_string(task->value) + ", run " + std::to_string(task->run) + ")"));
  }
  auto runs = PlanRuns(a, s, *p, task->value, Unended::kIgnore);
  if (!runs.ok()) return fail(runs.status());
  PlannedRun& run = (*runs)[static_cast<size_t>(task->run)];
  if (run.folder != task->folder) {
    return fail(Status::FailedPrecondition(ArrayTaskList(p->dir).string() + ": task " +
                                           std::to_string(a.slurm_task) + " names " + task->folder +
                                           ", but the study's plan gives that run " + run.folder));
  }
  // Run again (an earlier task of it failed): nothing of that attempt stays.
  std::error_code ec;
  fs::remove_all(run.dir, ec);
  if (ec) return fail(Status::Unavailable("cannot clear " + run.dir.string() + ": " + ec.message()));
  auto setup = LoadRunSetup(run.args);
  if (!setup.ok()) return fail(setup.status());
  out << "flotilla run: task " << a.slurm_task << " of " << p->dir.string() << ":" << run.which.substr(1) << ", into "
      << run.folder << " on " << HostName() << "\n"
      << std::flush;
  std::ostringstream report;
  const RunOutcome rc = RunOnce(run.args, *setup, report, err);
  if (fs::exists(run.dir)) (void)WriteFileAtomically((run.dir / "report.txt").string(), report.str());
  out << report.str() << std::flush;
  return rc.code;
}

}  // namespace flotilla::deploy
