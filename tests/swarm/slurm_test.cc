// Studies as Slurm job arrays on a cluster of the test's own (this machine
// as its one node, tests/swarm/slurm_cluster.h): a study run through the
// array is the study run here, history for history, with its script and
// task list as the user reads them; an array left running when its
// command is stopped is gathered by --resume, and what did not end (its
// tasks cancelled) runs again. One swarm over the nodes of an allocation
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
  // Submitted, then the command stopped (Ctrl-C): the array goes on.
  flotilla::deploy::ProcessGroup g;
  fs::create_directories(dir);
  const fs::path log = dir / "submit.log";
  ASSERT_TRUE(g.Spawn("flotilla run", {"/bin/sh", "-c", "exec " + kStudy + " --slurm --out " + (dir / "array").string()},
                      log.string())
                  .ok());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (ReadText(log).find("; waiting for it") == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  g.Signal(0, SIGINT);
  ASSERT_TRUE(g.WaitAll(30)) << ReadText(log);
  EXPECT_EQ(g.children()[0].exit_code, 3) << ReadText(log);
  EXPECT_NE(ReadText(log).find("goes on without this command"), std::string::npos) << ReadText(log);
  const std::string job = ReadText(dir / "array" / "slurm" / "job.txt");
  ASSERT_FALSE(job.empty());
  // Submitting it again into the same folder would run it twice: refused.
  const Outcome twice = Shell(kStudy + " --slurm --out " + (dir / "array").string());
  if (twice.output.find("still runs") != std::string::npos) {
    EXPECT_EQ(twice.code, 2) << twice.output;
  }
  // Its tasks cancelled, as a cluster's failure would end them: --resume
  // runs again every run that did not end, and the study is whole.
  Shell("scancel " + job);
  const Outcome resumed = Shell(kStudy + " --slurm --resume --out " + (dir / "array").string());
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  ExpectSameStudy(dir / "array", dir / "here");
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
