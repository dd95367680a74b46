#include "deploy/study/side_by_side.h"

#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <sstream>

#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/host_limits.h"
#include "deploy/launch/interrupt.h"
#include "deploy/launch/run_once.h"

namespace flotilla::deploy {
namespace {

// The child: one run, its report beside it, its code as the exit status.
[[noreturn]] void RunChild(const StudyTask& t) {
  std::ostringstream report;
  const RunOutcome rc = RunOnce(t.args, t.setup, report, std::cerr);
  std::error_code ec;
  if (std::filesystem::exists(t.dir, ec)) (void)WriteFileAtomically((t.dir / "report.txt").string(), report.str());
  std::cerr << std::flush;
  std::fflush(nullptr);
  // No exit handlers: they belong to the command, which goes on.
  _exit(rc.interrupted && rc.code != kExitInterrupted ? kExitInterrupted : rc.code);
}

int CoresHere() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
}

TaskEnd EndOf(int status) {
  // Killed: its run did not end as a run ends.
  return {WIFEXITED(status) ? WEXITSTATUS(status) : kExitSwarmFailed};
}

}  // namespace

JobsChoice DefaultJobs(int runs, int processes_per_run) {
  JobsChoice c;
  const int cores = CoresHere();
  c.jobs = cores;
  c.why = std::to_string(cores) + " core" + (cores == 1 ? "" : "s");
  const HostLimits h = ReadHostLimits();
  const int64_t per_run_tasks = static_cast<int64_t>(processes_per_run) * kThreadsPerProcess;
  if (h.tasks_free > 0 && h.tasks_free / per_run_tasks < c.jobs) {
    c.jobs = static_cast<int>(h.tasks_free / per_run_tasks);
    c.why = h.tasks_limit + " (" + std::to_string(h.tasks_free) + " threads free)";
  }
  const int64_t per_run_bytes = static_cast<int64_t>(processes_per_run) * kBytesPerProcess;
  if (h.memory_free_bytes > 0 && h.memory_free_bytes / per_run_bytes < c.jobs) {
    c.jobs = static_cast<int>(h.memory_free_bytes / per_run_bytes);
    c.why = h.memory_limit + " (" + std::to_string(h.memory_free_bytes >> 20) + " MiB free)";
  }
  c.jobs = std::clamp(c.jobs, 1, std::max(1, runs));
  return c;
}

bool RunSideBySide(const std::vector<StudyTask>& tasks, int jobs,
                   const std::function<void(size_t, const TaskEnd&)>& on_end) {
  // Blocked before the first fork: the children inherit it (each run's own
  // watcher takes the signals there), and this thread takes them below.
  const sigset_t stop = StopSignals();
  sigset_t before;
  pthread_sigmask(SIG_BLOCK, &stop, &before);
  struct Child {
    pid_t pid;
    size_t task;
  };
  std::vector<Child> running;
  size_t next = 0;
  bool stopped = false;
  while ((!stopped && next < tasks.size()) || !running.empty()) {
    while (!stopped && next < tasks.size() && running.size() < static_cast<size_t>(std::max(1, jobs))) {
      std::cout << std::flush;
      std::cerr << std::flush;
      const pid_t pid = fork();
      if (pid == 0) RunChild(tasks[next]);
      if (pid < 0) {
        std::cerr << "flotilla run: cannot start a run of the study (fork failed); it stops\n";
        stopped = true;
        break;
      }
      running.push_back({pid, next++});
    }
    // A stop signal, or a while; then every child that ended.
    const timespec tick{0, 50'000'000};
    const int sig = sigtimedwait(&stop, nullptr, &tick);
    if (sig > 0) {
      stopped = true;
      // Sent to this process alone (kill PID): the runs are told too.
      for (const Child& c : running) kill(c.pid, sig);
    }
    for (size_t i = 0; i < running.size();) {
      int status = 0;
      if (waitpid(running[i].pid, &status, WNOHANG) == running[i].pid) {
        const size_t task = running[i].task;
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
        on_end(task, EndOf(status));
      } else {
        ++i;
      }
    }
  }
  // One that came as the last child ended is this study's too.
  const timespec now{0, 0};
  if (sigtimedwait(&stop, nullptr, &now) > 0) stopped = true;
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
  return stopped;
}

}  // namespace flotilla::deploy
