// The files of a study's Slurm job array: the task list read back, a
// task's command line, the options --sbatch takes; a Slurm node's command
// line (--hosts slurm). (The array and the allocation run on a cluster of
// the test's own in tests/swarm/slurm_test.cc.)
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "deploy/launch/remote_host.h"
#include "deploy/study/slurm_array.h"

namespace {

namespace fs = std::filesystem;
using flotilla::deploy::ArrayJob;

fs::path Fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("flotilla-sbatch-files-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(SlurmArrayTest, TheScriptAndTheTaskListSayWhatEachTaskRuns) {
  const fs::path dir = Fresh("write");
  ArrayJob job;
  job.study_dir = dir;
  job.name = "flotilla-delay";
  job.tasks = {{0, 0, 1, "value-0/run-1"}, {1, 2, 0, "value-2/run-0"}};
  job.command = {"/opt/flotilla/bin/flotilla", "run", "my scenario.textproto", "--out", dir.string()};
  job.work_dir = "/home/me";
  job.at_once = 3;
  job.sbatch_options = {"--partition=short", "-t 30"};
  ASSERT_TRUE(flotilla::deploy::WriteArray(job).ok());
  const std::string script = Read(flotilla::deploy::ArrayScript(dir));
  EXPECT_EQ(script.rfind("#!/bin/bash\n", 0), 0u) << script;
  for (const std::string& line : std::vector<std::string>{"#SBATCH --array=0-1%3", "#SBATCH --chdir=/home/me", "#SBATCH --cpus-per-task=1",
                                 "#SBATCH --partition=short", "#SBATCH -t 30", "#SBATCH --job-name=flotilla-delay",
                                 "#SBATCH --output=" + (dir / "slurm" / "task-%a.out").string()}) {
    EXPECT_NE(script.find("\n" + line + "\n"), std::string::npos) << line << "\n" << script;
  }
  // The user's options come after flotilla's, so that theirs win.
  EXPECT_LT(script.find("--cpus-per-task"), script.find("--partition=short"));
  EXPECT_NE(script.find("exec /opt/flotilla/bin/flotilla run 'my scenario.textproto' --out " + dir.string() +
                        " --slurm-task \"$SLURM_ARRAY_TASK_ID\"\n"),
            std::string::npos)
      << script;
  EXPECT_EQ(flotilla::deploy::CountArrayTasks(dir), 2u);
  auto t = flotilla::deploy::ReadArrayTask(dir, 1);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->value, 2u);
  EXPECT_EQ(t->run, 0);
  EXPECT_EQ(t->folder, "value-2/run-0");
  auto none = flotilla::deploy::ReadArrayTask(dir, 2);
  EXPECT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no task 2"), std::string::npos) << none.status().message();
  fs::remove_all(dir);
}

// sbatch splits an #SBATCH line at blanks: a folder with one is quoted, a
// job's name made plain, and a folder no script can name refused.
TEST(SlurmArrayTest, FoldersWithBlanksAreQuotedForSbatch) {
  const fs::path dir = Fresh("blank") / "my study";
  ArrayJob job;
  job.study_dir = dir;
  job.name = "flotilla-my study";
  job.tasks = {{0, 0, 0, "run-0"}};
  job.command = {"/bin/flotilla", "run", "s.textproto"};
  job.work_dir = "/home/me/lab notes";
  ASSERT_TRUE(flotilla::deploy::WriteArray(job).ok());
  const std::string script = Read(flotilla::deploy::ArrayScript(dir));
  for (const std::string& line : std::vector<std::string>{
           "#SBATCH --job-name=flotilla-my-study", "#SBATCH --chdir=\"/home/me/lab notes\"",
           "#SBATCH --output=\"" + (dir / "slurm" / "task-%a.out").string() + "\""}) {
    EXPECT_NE(script.find("\n" + line + "\n"), std::string::npos) << line << "\n" << script;
  }
  job.work_dir = "/home/me/\"quoted\"";
  const auto refused = flotilla::deploy::WriteArray(job);
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("a folder an sbatch script cannot name"), std::string::npos) << refused.message();
  fs::remove_all(dir.parent_path());
}

TEST(SlurmArrayTest, AnEditedTaskListIsReadWithItsPlaceNamed) {
  const fs::path dir = Fresh("bad");
  fs::create_directories(dir / "slurm");
  std::ofstream(dir / "slurm" / "tasks.txt") << "# task value run folder\n0 0 0 run-0\n1 zero 0 run-1\n";
  auto t = flotilla::deploy::ReadArrayTask(dir, 1);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find((dir / "slurm" / "tasks.txt").string() +
                                      ":3: expected \"TASK VALUE RUN FOLDER\", got \"1 zero 0 run-1\""),
            std::string::npos)
      << t.status().message();
  const fs::path none = Fresh("none");
  EXPECT_FALSE(flotilla::deploy::ReadArrayTask(none, 0).ok());
  fs::remove_all(none);
  fs::remove_all(dir);
}

TEST(SlurmArrayTest, ATaskRepeatsTheStudysCommandButWhatOnlyTheSubmitterDoes) {
  const std::vector<std::string> given = {"--log-level", "info", "run", "s.textproto", "--runs", "4",
                                          "--sweep=link.delay=0.5,1", "--slurm", "--sbatch=--time=10",
                                          "--jobs", "2", "--resume", "--compare-agents", "--format=json",
                                          "--out", "old", "--virtual-time"};
  const auto c = flotilla::deploy::TaskCommand("/bin/flotilla", given, "/study");
  const std::vector<std::string> want = {"/bin/flotilla", "--log-level", "info", "run", "s.textproto",
                                         "--runs", "4", "--sweep=link.delay=0.5,1", "--virtual-time",
                                         "--out", "/study"};
  EXPECT_EQ(c, want);
}

TEST(SlurmArrayTest, SbatchTakesOneOptionOnOneLine) {
  EXPECT_TRUE(flotilla::deploy::CheckSbatchOption("--partition=short").ok());
  EXPECT_TRUE(flotilla::deploy::CheckSbatchOption("-t 30").ok());
  EXPECT_FALSE(flotilla::deploy::CheckSbatchOption("partition=short").ok());
  EXPECT_FALSE(flotilla::deploy::CheckSbatchOption("--time=1\n#SBATCH --x").ok());
  EXPECT_FALSE(flotilla::deploy::CheckSbatchOption("").ok());
  EXPECT_EQ(flotilla::deploy::ShellWord("a b'c"), "'a b'\\''c'");
  EXPECT_EQ(flotilla::deploy::ShellWord("--sweep=link.delay=0.5,1"), "--sweep=link.delay=0.5,1");
  EXPECT_EQ(flotilla::deploy::ShellWord(""), "''");
  EXPECT_EQ(flotilla::deploy::ShellWord("$HOME"), "'$HOME'");
}

TEST(SlurmReachTest, ANodeIsReachedBySrunAndAnyOtherHostBySsh) {
  flotilla::deploy::HostSpec node;
  node.name = "n2";
  node.srun = {"n2", "/opt/slurm/bin/srun"};
  const std::vector<std::string> want = {"/opt/slurm/bin/srun", "--nodes=1", "--ntasks=1", "--nodelist=n2",
                                         "--overlap", "--unbuffered", "--quiet", "--job-name=flotilla-host",
                                         "/bin/flotilla", "host"};
  EXPECT_EQ(flotilla::deploy::ReachArgv(node, {"/bin/flotilla", "host"}), want);
  flotilla::deploy::HostSpec board;
  board.name = "board";
  board.ssh.host = "10.0.0.2";
  EXPECT_EQ(flotilla::deploy::ReachArgv(board, {"/bin/flotilla", "host"})[0], "/usr/bin/ssh");
}

}  // namespace
