// A study's runs side by side (`flotilla run --runs N --jobs K`): each run
// a child process of the command (forked while the command has no thread of
// its own), which runs it as a lone `flotilla run` would (RunOnce) into its
// own run folder, on a DDS domain leased for it, and exits with the run's
// code; at most K at a time. Ctrl-C or SIGTERM stops the runs going (each
// is told, as the terminal tells them all) and starts no more.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <vector>

#include "deploy/io/scenario_io.h"
#include "deploy/launch/run_args.h"

namespace flotilla::deploy {

struct StudyTask {
  RunArgs args;                // one run: its overrides, its out_dir
  SimSetup setup;              // resolved (LoadRunSetup) before the fork: bad input is said here
  std::filesystem::path dir;   // = args.out_dir
};

// How a child ended: the run's exit code (kExitInterrupted: a stop came
// while it ran; a child killed by a signal: the swarm failed).
struct TaskEnd {
  int code = 0;
};

// The jobs a study runs at once by default: one a core, no more than the
// host's limits allow for `processes_per_run` processes, no more than the
// runs; and why, for the study's first line.
struct JobsChoice {
  int jobs = 1;
  std::string why;
};
JobsChoice DefaultJobs(int runs, int processes_per_run);

// Runs `tasks` at most `jobs` at a time, calling `on_end(i, end)` in this
// thread as each ends (in the order they end); true when stopped by a signal.
bool RunSideBySide(const std::vector<StudyTask>& tasks, int jobs,
                   const std::function<void(size_t, const TaskEnd&)>& on_end);

}  // namespace flotilla::deploy
