#include "deploy/study/slurm_array.h"

#include <cctype>
#include <fstream>
#include <set>
#include <sstream>

#include "deploy/io/atomic_file.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;

// The submitting command's own options, with whether each takes a value.
const std::set<std::string>& SubmitterOnlyWithValue() {
  static const std::set<std::string> k{"--sbatch", "--jobs", "--out", "--format"};
  return k;
}
const std::set<std::string>& SubmitterOnlyFlags() {
  static const std::set<std::string> k{"--slurm", "--resume", "--compare-agents"};
  return k;
}

// A value on an #SBATCH line: sbatch splits the line at blanks, and takes a
// value in double quotes whole.
std::string SbatchValue(const std::string& v) {
  return v.find_first_of(" \t") == std::string::npos ? v : "\"" + v + "\"";
}

// A job's name of plain characters (Slurm shows it in squeue's columns).
std::string PlainName(const std::string& name) {
  std::string n = name;
  for (char& c : n) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '-';
  }
  return n;
}

std::string Script(const ArrayJob& job) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# A flotilla study as a Slurm job array, one run a task, written by `flotilla run --slurm`.\n"
    << "# Task N runs the run on line N of tasks.txt (beside this script) into its folder under\n"
    << "# " << job.study_dir.string() << ", and exits with that run's exit code.\n"
    << "# Edit it freely and submit it again with sbatch; the same `flotilla run ... --slurm --resume`\n"
    << "# gathers the study's table once the array has ended, and runs again what did not end.\n"
    << "# The study folder and flotilla must be on a file system every node shares.\n"
    << "#SBATCH --job-name=" << PlainName(job.name) << "\n"
    << "#SBATCH --array=0-" << job.tasks.size() - 1 << (job.at_once > 0 ? "%" + std::to_string(job.at_once) : "")
    << "\n"
    << "#SBATCH --output=" << SbatchValue((ArrayDir(job.study_dir) / "task-%a.out").string()) << "\n"
    << "#SBATCH --chdir=" << SbatchValue(job.work_dir.string()) << "\n"
    << "#SBATCH --cpus-per-task=" << job.cpus_per_task << "\n";
  for (const std::string& o : job.sbatch_options) s << "#SBATCH " << o << "\n";
  s << "\nexec";
  for (const std::string& w : job.command) s << " " << ShellWord(w);
  s << " --slurm-task \"$SLURM_ARRAY_TASK_ID\"\n";
  return s.str();
}

std::string TaskList(const ArrayJob& job) {
  std::ostringstream s;
  s << "# task value run folder: task N of the array runs the run of value V (the sweep's, from 0) and index R\n"
    << "# into FOLDER under the study folder\n";
  for (const ArrayTask& t : job.tasks) s << t.task << " " << t.value << " " << t.run << " " << t.folder << "\n";
  return s.str();
}

}  // namespace

fs::path ArrayDir(const fs::path& study_dir) { return study_dir / "slurm"; }
fs::path ArrayScript(const fs::path& study_dir) { return ArrayDir(study_dir) / "study.sbatch"; }
fs::path ArrayTaskList(const fs::path& study_dir) { return ArrayDir(study_dir) / "tasks.txt"; }

Status WriteArray(const ArrayJob& job) {
  if (job.tasks.empty()) return Status::InvalidArgument("a job array of no task");
  for (const fs::path& p : {job.study_dir, job.work_dir}) {
    if (p.string().find_first_of("\"\n\r") != std::string::npos) {
      return Status::InvalidArgument(p.string() + ": a folder an sbatch script cannot name (a double quote or a line "
                                                  "break in it); give --out, or run from, another");
    }
  }
  std::error_code ec;
  fs::create_directories(ArrayDir(job.study_dir), ec);
  if (ec) return Status::Unavailable("cannot create " + ArrayDir(job.study_dir).string() + ": " + ec.message());
  if (Status st = WriteFileAtomically(ArrayTaskList(job.study_dir).string(), TaskList(job)); !st.ok()) return st;
  return WriteFileAtomically(ArrayScript(job.study_dir).string(), Script(job));
}

StatusOr<ArrayTask> ReadArrayTask(const fs::path& study_dir, int task) {
  const fs::path path = ArrayTaskList(study_dir);
  std::ifstream in(path);
  if (!in) return Status::NotFound(path.string() + ": cannot read the study's task list");
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    ArrayTask t;
    std::string rest;
    if (!(fields >> t.task >> t.value >> t.run >> t.folder) || (fields >> rest) || t.task < 0 || t.run < 0) {
      return Status::InvalidArgument(path.string() + ":" + std::to_string(number) +
                                     ": expected \"TASK VALUE RUN FOLDER\", got \"" + line + "\"");
    }
    if (t.task == task) return t;
  }
  return Status::NotFound(path.string() + ": no task " + std::to_string(task) + " in the study's task list");
}

size_t CountArrayTasks(const fs::path& study_dir) {
  std::ifstream in(ArrayTaskList(study_dir));
  size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty() && line[0] != '#';
  return n;
}

std::vector<std::string> TaskCommand(const fs::path& program, const std::vector<std::string>& given,
                                     const fs::path& study_dir) {
  std::vector<std::string> c{program.string()};
  for (size_t i = 0; i < given.size(); ++i) {
    const std::string& w = given[i];
    const std::string name = w.substr(0, w.find('='));
    if (SubmitterOnlyFlags().count(w)) continue;
    if (SubmitterOnlyWithValue().count(name)) {
      if (name == w) ++i;  // "--out DIR": its value is the next word
      continue;
    }
    c.push_back(w);
  }
  c.push_back("--out");
  c.push_back(study_dir.string());
  return c;
}

Status CheckSbatchOption(const std::string& option) {
  if (option.empty() || option[0] != '-') {
    return Status::InvalidArgument("--sbatch " + option +
                                   ": expected one sbatch option, such as --sbatch=--partition=short");
  }
  if (option.find_first_of("\n\r") != std::string::npos) {
    return Status::InvalidArgument("--sbatch: an option on one line (it becomes one #SBATCH line of the script)");
  }
  return Status::Ok();
}

std::string ShellWord(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                             "0123456789-_./=:,+@%") == std::string::npos;
  if (plain) return word;
  std::string q = "'";
  for (char ch : word) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

}  // namespace flotilla::deploy
