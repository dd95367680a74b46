// A study as a Slurm job array (`flotilla run --runs N --sweep ... --slurm`):
// the study's runs that have not ended written as an array (one run a task,
// deploy/study/slurm_array.h), submitted with sbatch, and waited for; its
// table is then gathered from the run folders as a local study's would be
// (deploy/study/run_study.h). Ctrl-C while waiting leaves the array
// running: the same command with --resume waits for it again, gathers it,
// and submits again what did not end. The job's id is kept in
// STUDY/slurm/job.txt.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "deploy/io/scenario_io.h"
#include "deploy/launch/run_args.h"
#include "deploy/study/study_plan.h"

namespace flotilla::deploy {

struct ArrayOutcome {
  bool detached = false;  // Ctrl-C: the array goes on without this command
  std::string job;        // the last job this command submitted or waited for ("" none)
};

// Submits the runs of `p` that have not ended (all of them without
// --resume) and waits for the array to end; with --resume, first waits for
// the study's job if it still runs. Progress goes to `out`.
StatusOr<ArrayOutcome> RunArray(const RunArgs& a, const SimSetup& s, const StudyPlan& p, std::ostream& out);

// Whether Slurm's commands are here (sbatch on PATH), before anything is made.
Status CheckSlurmHere();

// The id of the study's last job ("" none), from STUDY/slurm/job.txt.
std::string SavedArrayJob(const std::filesystem::path& study_dir);

// `--slurm-task N`: task N of the study in --out, one run as its task
// list says; the run's exit code.
int RunArrayTask(const RunArgs& a, const SimSetup& s, std::ostream& out, std::ostream& err);

}  // namespace flotilla::deploy
