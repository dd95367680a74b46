// Studies as Slurm job arrays on a cluster of the test's own (this machine
// as its one node, tests/swarm/slurm_cluster.h): a study run through the
// array is the study run here, history for history, with its script and
// task list as the user reads them; an array left running when its
// command is stopped is waited for and gathered by --resume, what did not
// end (its tasks cancelled) is named, and runs again. One swarm over the nodes of an allocation
// (`--hosts slurm`), a node in each host of a namespace lab.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <memory>
#include <set>
#include <thread>

#include "tests/swarm/netns_lab.h"
#include "tests/swarm/slurm_cluster.h"
#include "tests/swarm/swarm_harness.h"

namespace {

using namespace flotilla::swarm_testing;

// Two values of the delay, two runs each, in virtual time: each run a
// function of its seed.
const std::string kStudy = kBin + " run " + kSrc + "/tests/swarm/chain4_8.textproto --virtual-time --runs 2 " +
                           "--sweep link.delay=0.5,2 --target-yield 1 --no-record";
const std::vector<std::string> kRuns = {"value-0/run-0", "value-0/run-1", "value-1/run-0", "value-1/run-1"};

class SlurmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (auto why = SlurmCluster::Unavailable()) GTEST_SKIP() << "no Slurm cluster here: " << *why;
    cluster_ = std::make_unique<SlurmCluster>();
    ASSERT_TRUE(cluster_->ok()) << cluster_->error();
  }
  void TearDown() override {
    if (cluster_ && HasFailure()) std::printf("--- the cluster's logs\n%s", cluster_->Logs().c_str());
  }

  // The same study run here, one run after another.
  static void ExpectSameStudy(const fs::path& array, const fs::path& here) {
    for (const std::string& run : kRuns) {
      const std::string h = ReadText(array / run / "history.pb");
      EXPECT_FALSE(h.empty()) << run;
      EXPECT_EQ(h, ReadText(here / run / "history.pb")) << run << ": another history through the array";
    }
    const nlohmann::json a = ReadJson(array / "study.json"), b = ReadJson(here / "study.json");
    ASSERT_EQ(a["values"].size(), 2u) << a.dump();
    for (size_t v = 0; v < 2; ++v) {
      for (const char* k : {"runs", "reached_target_fraction", "final_yield_mean", "target_yield_time_mean_s",
                            "wrong_structures_per_run", "aborted_per_run"}) {
        EXPECT_EQ(a["values"][v]["summary"][k], b["values"][v]["summary"][k]) << "value " << v << ": " << k;
      }
    }
    EXPECT_TRUE(a["slurm"]["missing_runs"].empty()) << a.dump();
  }

  std::unique_ptr<SlurmCluster> cluster_;
};

TEST_F(SlurmTest, AStudyAsAJobArrayIsTheStudyRunHere) {
  const fs::path dir = FreshDir("slurm-array");
  const Outcome here = Shell(kStudy + " --jobs 1 --out " + (dir / "here").string());
  ASSERT_EQ(here.code, 0) << here.output;
  const Outcome array = Shell(kStudy + " --slurm --sbatch=--time=10 --jobs 2 --out " + (dir / "array").string());
  ASSERT_EQ(array.code, 0) << array.output;
  EXPECT_NE(array.output.find("as a Slurm job array"), std::string::npos) << array.output;
  EXPECT_NE(array.output.find("an array of 4 tasks"), std::string::npos) << array.output;
  ExpectSameStudy(dir / "array", dir / "here");
  // The script as the user reads it, and each task's own output.
  const std::string script = ReadText(dir / "array" / "slurm" / "study.sbatch");
  for (const char* line : {"\n#SBATCH --array=0-3%2\n", "\n#SBATCH --time=10\n", " --slurm-task \"$SLURM_ARRAY_TASK_ID\"\n"}) {
    EXPECT_NE(script.find(line), std::string::npos) << line << "\n" << script;
  }
  const std::string exec = script.substr(script.find("\nexec "));
  for (const char* submitter : {" --slurm ", " --jobs ", " --sbatch"}) {
    EXPECT_EQ(exec.find(submitter), std::string::npos) << "a task submits nothing:\n" << exec;
  }
  for (int t = 0; t < 4; ++t) {
    const std::string out = ReadText(dir / "array" / "slurm" / ("task-" + std::to_string(t) + ".out"));
    EXPECT_NE(out.find("flotilla run: task " + std::to_string(t) + " of "), std::string::npos) << out;
    EXPECT_NE(out.find("target yield reached"), std::string::npos) << out;
  }
#ifdef FLOTILLA_PYTHON_RUN
  const Outcome py = Shell(std::string(FLOTILLA_PYTHON_RUN) + " -c 'import flotilla; s = flotilla.Study(\"" +
                           (dir / "array").string() + "\"); r = s.per_run(); " +
                           "assert s.values == [0.5, 2.0] and s.missing == [], s; " +
                           "assert list(r[\"run\"]) == [0, 1, 0, 1] and r[\"reached\"].all(), r; " +
                           "assert s.run(1, 1).history().modules == 8'");
  EXPECT_EQ(py.code, 0) << py.output;
#endif
  // A study whose runs have all ended is gathered again without a job.
  fs::remove(dir / "array" / "study.json");
  const Outcome gathered = Shell(kStudy + " --slurm --resume --out " + (dir / "array").string());
  ASSERT_EQ(gathered.code, 0) << gathered.output;
  EXPECT_NE(gathered.output.find("every run of the study has ended; gathering it"), std::string::npos)
      << gathered.output;
  ExpectSameStudy(dir / "array", dir / "here");
  Done(dir);
}

TEST_F(SlurmTest, AnArrayLeftRunningIsGatheredAndWhatDidNotEndRunsAgain) {
  const fs::path dir = FreshDir("slurm-resume");
  const Outcome here = Shell(kStudy + " --jobs 1 --out " + (dir / "here").string());
  ASSERT_EQ(here.code, 0) << here.output;
  const fs::path array = dir / "array", job = array / "slurm" / "job.txt";
  // Tasks that may not start for an hour: the array is there, pending,
  // for as long as the test needs.
  const std::string later = kStudy + " --slurm --sbatch=--begin=now+3600 --out " + array.string();
  flotilla::deploy::ProcessGroup g;
  fs::create_directories(dir);
  auto wait_for = [](const fs::path& log, const std::string& text) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (ReadText(log).find(text) == std::string::npos && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return ReadText(log).find(text) != std::string::npos;
  };
  auto job_id = [&] { return ReadText(job).substr(0, ReadText(job).find('\n')); };
  // Submitted, then the command stopped (Ctrl-C): the array goes on.
  const fs::path first_log = dir / "first.log", second_log = dir / "second.log";
  ASSERT_TRUE(g.Spawn("first", {"/bin/sh", "-c", "exec " + later}, first_log.string()).ok());
  ASSERT_TRUE(wait_for(first_log, "; waiting for it")) << ReadText(first_log);
  const std::string first = job_id();
  g.Signal(0, SIGINT);
  ASSERT_TRUE(g.WaitAll(30)) << ReadText(first_log);
  EXPECT_EQ(g.children()[0].exit_code, 3) << ReadText(first_log);
  EXPECT_TRUE(wait_for(first_log, "job " + first + " goes on without this command")) << ReadText(first_log);
  // Submitting it again without --resume would run it twice: refused.
  const Outcome twice = Shell(kStudy + " --slurm --out " + array.string());
  EXPECT_EQ(twice.code, 2) << twice.output;
  EXPECT_NE(twice.output.find("its job " + first + " still runs; --resume waits for it"), std::string::npos)
      << twice.output;
  // --resume waits for it; cancelled, its runs go into a new array, and
  // that one cancelled too, the command gathers what there is, names the
  // runs that did not end, and exits 4.
  ASSERT_TRUE(g.Spawn("second", {"/bin/sh", "-c", "exec " + later + " --resume"}, second_log.string()).ok());
  ASSERT_TRUE(wait_for(second_log, "the study's job " + first + " still runs; waiting for it")) << ReadText(second_log);
  Shell("scancel " + first);
  ASSERT_TRUE(wait_for(second_log, "an array of 4 tasks")) << ReadText(second_log);
  const std::string second = job_id();
  EXPECT_NE(second, first);
  Shell("scancel " + second);
  ASSERT_TRUE(g.WaitAll(60)) << ReadText(second_log);
  const std::string told = ReadText(second_log);
  EXPECT_EQ(g.children()[1].exit_code, 4) << told;
  EXPECT_NE(told.find("run 2/2: did not end (its folder value-1/run-1"), std::string::npos) << told;
  EXPECT_NE(told.find("study incomplete (4 runs did not end: --resume runs them)"), std::string::npos) << told;
  EXPECT_EQ(ReadJson(array / "study.json")["slurm"]["missing_runs"].size(), 4u);
  // As after a cluster's failure: --resume runs again every run that did
  // not end, and the study is whole.
  const Outcome resumed = Shell(kStudy + " --slurm --resume --out " + array.string());
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("an array of 4 tasks"), std::string::npos) << resumed.output;
  ExpectSameStudy(array, dir / "here");
  Done(dir);
}

// An sbatch job of three nodes, each a host of a namespace lab (its own
// address, its own slurmd): `flotilla run --hosts slurm` in its script
// takes the nodes as the hosts, starts b's and c's share of the agents by
// srun, and the swarm assembles as over ssh, every file back in the run
// folder and nothing left running.
TEST(SlurmHostsTest, ASwarmOverTheNodesOfAnAllocationAssembles) {
  if (auto why = NetnsLab::Unavailable()) GTEST_SKIP() << "no namespace lab here: " << *why;
  if (auto why = SlurmCluster::Unavailable()) GTEST_SKIP() << "no Slurm cluster here: " << *why;
  NetnsLab lab(3);
  ASSERT_TRUE(lab.ok()) << lab.error();
  SlurmCluster cluster(lab);
  ASSERT_TRUE(cluster.ok()) << cluster.error();
  const fs::path dir = FreshDir("slurm-hosts");
  fs::create_directories(dir);
  const std::string run = kBin + " run " + kSrc + "/deploy/scenarios/swarm_chain.textproto --hosts slurm --out " +
                          (dir / "run").string() + " --domain 3 --target-yield 2 --no-record" + Join(kFast);
  const Outcome job = Shell(cluster.In("/usr/bin/sbatch --wait --nodes=3 --output=" + (dir / "job.out").string() +
                                       " --wrap \"" + run + "\""));
  EXPECT_EQ(job.code, 0) << job.output << ReadText(dir / "job.out") << cluster.Logs();
  const nlohmann::json sum = ReadJson(dir / "run" / "summary.json");
  EXPECT_EQ(sum["exit_code"], 0) << sum.dump();
  std::set<std::string> hosts;
  for (const auto& h : sum["hosts"]) hosts.insert(h["name"].get<std::string>());
  EXPECT_EQ(hosts, (std::set<std::string>{"a", "b", "c"})) << sum["hosts"].dump();
  for (int p = 0; p < 24; ++p) {
    EXPECT_TRUE(fs::exists(dir / "run" / ("agent-" + std::to_string(p) + ".json"))) << "agent " << p;
  }
  EXPECT_TRUE(fs::exists(dir / "run" / "host-b.log"));
  EXPECT_EQ(Shell("/usr/bin/pgrep -f '[f]lotilla-agent'").code, 1) << "an agent process is left";
  if (HasFailure()) std::printf("%s", cluster.Logs().c_str());
  Done(dir / "run");
  fs::remove_all(dir);
}

}  // namespace
