// The files of a study's Slurm job array, in STUDY/slurm/: the batch script
// (study.sbatch, plain and editable: sbatch reads it again as it is) and
// the task list (tasks.txt: task N runs the run in the folder on its line).
// A task is the study's own command line again, with --slurm-task N: it
// plans the study as the command that submitted it did, and runs that one
// run, so a run of the array is the run a local study would have run.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "synth/status.h"

namespace flotilla::deploy {

struct ArrayTask {
  int task = 0;       // its index in the array (SLURM_ARRAY_TASK_ID)
  size_t value = 0;   // the sweep value's index
  int run = 0;        // the run's index at that value
  std::string folder; // "value-0/run-2", under the study folder
};

struct ArrayJob {
  std::filesystem::path study_dir;
  std::string name;                        // the job's name (the study's)
  std::vector<ArrayTask> tasks;            // numbered 0.. in order
  std::vector<std::string> command;        // a task's command line, up to --slurm-task
  std::filesystem::path work_dir;          // where it runs (the submitter's working directory)
  int at_once = 0;                         // tasks running at once (0: as the cluster gives; --jobs)
  int cpus_per_task = 1;
  std::vector<std::string> sbatch_options; // the user's, after flotilla's own (a later one wins)
};

// The folder of the array's files, the script and the task list in it.
std::filesystem::path ArrayDir(const std::filesystem::path& study_dir);
std::filesystem::path ArrayScript(const std::filesystem::path& study_dir);
std::filesystem::path ArrayTaskList(const std::filesystem::path& study_dir);

// study.sbatch and tasks.txt, each written whole or not at all.
Status WriteArray(const ArrayJob& job);

// Line `task` of a study's task list; an error names the file and line.
StatusOr<ArrayTask> ReadArrayTask(const std::filesystem::path& study_dir, int task);

// How many tasks the study's task list holds (0 when it has none).
size_t CountArrayTasks(const std::filesystem::path& study_dir);

// A task's command line from the study's (flotilla's arguments after its
// program name): what only the submitting command does (--slurm, --sbatch,
// --jobs, --resume, --compare-agents, --format, --out) taken out, and the
// study folder given as --out.
std::vector<std::string> TaskCommand(const std::filesystem::path& program, const std::vector<std::string>& given,
                                     const std::filesystem::path& study_dir);

// An sbatch option as --sbatch gives it: one option ("--partition=short",
// "-t 30"), on one line; otherwise why not.
Status CheckSbatchOption(const std::string& option);

// `word` quoted for bash, as the script writes its command.
std::string ShellWord(const std::string& word);

}  // namespace flotilla::deploy
