// A Slurm cluster of the test's own: its own munge daemon (key and socket
// in a private folder) and its own slurmctld and slurmd on ports no system
// cluster uses, all run as root (Debian's slurm-wlm and munge). Either this
// machine is its one node, or each host of a namespace lab
// (tests/swarm/netns_lab.h) is a node ("a", "b", ...) with the lab's
// address, slurmctld on "a". While it is up, SLURM_CONF names it in the
// test's environment, so every command the test starts reaches it (in
// the lab, from host a: In()). Everything it started is stopped when it
// goes, and what an earlier test process left (it was killed) when the
// next one starts.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tests/swarm/netns_lab.h"
#include "tests/swarm/swarm_harness.h"

namespace flotilla::swarm_testing {

class SlurmCluster {
 public:
  static constexpr int kCtldPort = 6927;  // slurmd takes the next one

  // Why no cluster can be made here (not root, no Slurm or munge), or nothing.
  static std::optional<std::string> Unavailable() {
    if (geteuid() != 0) return "a Slurm cluster of the test's own needs root";
    for (const char* p : {"/usr/sbin/munged", "/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/bin/sbatch",
                          "/usr/bin/squeue", "/usr/bin/sinfo", "/usr/bin/srun", "/usr/bin/scontrol"}) {
      if (access(p, X_OK) != 0) return std::string(p) + " is missing (deploy/setup.sh installs it)";
    }
    return std::nullopt;
  }

  // This machine, one node.
  SlurmCluster() : dir_(fs::temp_directory_path() / ("flotilla-slurm-" + std::to_string(getpid()))) {
    nodes_.push_back({HostName(), "", -1});
    made_ = Make();
  }
  // A node in each of `lab`'s hosts.
  explicit SlurmCluster(const NetnsLab& lab)
      : dir_(fs::temp_directory_path() / ("flotilla-slurm-" + std::to_string(getpid()))), lab_(&lab) {
    for (int i = 0; i < lab.hosts(); ++i) nodes_.push_back({std::string(1, static_cast<char>('a' + i)), lab.address(i), i});
    made_ = Make();
  }
  ~SlurmCluster() {
    unsetenv("SLURM_CONF");
    Stop(dir_);
  }
  SlurmCluster(const SlurmCluster&) = delete;
  SlurmCluster& operator=(const SlurmCluster&) = delete;

  bool ok() const { return made_; }
  const std::string& error() const { return error_; }
  // `cmd` as the cluster's clients run it: on host a in a lab.
  std::string In(const std::string& cmd) const { return lab_ ? lab_->In(0, cmd) : cmd; }
  // The daemons' logs, for a failed test.
  std::string Logs() const {
    std::string all;
    for (const auto& e : fs::directory_iterator(dir_)) {
      if (e.path().extension() == ".log") all += "--- " + e.path().filename().string() + "\n" + ReadText(e.path());
    }
    return all;
  }

 private:
  struct Node {
    std::string name, address;  // address empty: this machine's own
    int host;                   // the lab's host it runs in; -1 none
  };

  // The network namespace alone (nsenter), not `ip netns exec`, which
  // mounts a sysfs of its own: slurmd needs the machine's cgroup file system.
  std::string OnNode(const Node& n, const std::string& cmd) const {
    return n.host >= 0 ? "/usr/bin/nsenter --net=/run/netns/" + lab_->ns(n.host) + " " + cmd : cmd;
  }

  bool Make() {
    RemoveStale();
    fs::create_directories(dir_ / "state");
    const std::string d = dir_.string();
    const Outcome munge = Shell("head -c 1024 /dev/urandom > " + d + "/munge.key && chmod 0400 " + d +
                                "/munge.key && /usr/sbin/munged --force --socket=" + d + "/munge.sock --key-file=" + d +
                                "/munge.key --pid-file=" + d + "/munged.pid --log-file=" + d +
                                "/munged.log --seed-file=" + d + "/munged.seed");
    if (munge.code != 0) return Fail("munged did not start: " + munge.output);
    WriteConf();
    setenv("SLURM_CONF", (dir_ / "slurm.conf").c_str(), 1);
    const Outcome ctld = Shell(OnNode(nodes_[0], "/usr/sbin/slurmctld"));
    if (ctld.code != 0) return Fail("slurmctld did not start: " + ctld.output);
    for (const Node& n : nodes_) {
      fs::create_directories(dir_ / ("spool-" + n.name));
      const Outcome slurmd = Shell(OnNode(n, "/usr/sbin/slurmd -N " + n.name));
      if (slurmd.code != 0) return Fail("slurmd " + n.name + " did not start: " + slurmd.output + Logs());
    }
    // Every node idle once its slurmd has registered with the controller.
    for (int i = 0; i < 300; ++i) {
      const std::string states = Shell(In("/usr/bin/sinfo --noheader --Node --format=%t")).output;
      size_t idle = 0;
      for (size_t at = states.find("idle"); at != std::string::npos; at = states.find("idle", at + 1)) ++idle;
      if (idle == nodes_.size()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return Fail("the nodes never came up idle: " + Shell(In("/usr/bin/sinfo --Node")).output + Logs());
  }

  void WriteConf() const {
    const std::string d = dir_.string();
    std::ofstream c(dir_ / "slurm.conf");
    // slurmctld runs only where the machine's name is its host's name.
    const Node& ctl = nodes_[0];
    c << "ClusterName=flotilla-test\nSlurmctldHost=" << HostName() << (ctl.address.empty() ? "" : "(" + ctl.address + ")")
      << "\nSlurmctldPort=" << kCtldPort << "\nSlurmdPort=" << kCtldPort + 1 << "\nSlurmUser=root\nSlurmdUser=root\n"
      << "AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket=" << d << "/munge.sock\n"
      << "StateSaveLocation=" << d << "/state\nSlurmdSpoolDir=" << d << "/spool-%n\n"
      << "SlurmctldPidFile=" << d << "/slurmctld.pid\nSlurmdPidFile=" << d << "/slurmd-%n.pid\n"
      << "SlurmctldLogFile=" << d << "/slurmctld.log\nSlurmdLogFile=" << d << "/slurmd-%n.log\n"
      << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nMpiDefault=none\n"
      << "SchedulerType=sched/backfill\nSelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n"
      << "ReturnToService=2\n";
    std::string names;
    for (const Node& n : nodes_) {
      c << "NodeName=" << n.name << (n.address.empty() ? "" : " NodeAddr=" + n.address)
        << " CPUs=" << std::thread::hardware_concurrency() << " State=UNKNOWN\n";
      names += (names.empty() ? "" : ",") + n.name;
    }
    c << "PartitionName=debug Nodes=" << names << " Default=YES MaxTime=INFINITE State=UP\n";
  }

  static std::string HostName() {
    const std::string named = Shell("hostname -s").output;
    return named.substr(0, named.find('\n'));
  }

  bool Fail(const std::string& why) {
    error_ = why;
    return false;
  }

  // The daemons of `dir`, by their pid files (a pid that is now another
  // program's is left alone), then the folder.
  static void Stop(const fs::path& dir) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      if (e.path().extension() != ".pid") continue;
      std::ifstream in(e.path());
      pid_t pid = 0;
      if (!(in >> pid) || pid <= 1) continue;
      const std::string daemon = e.path().stem().string().substr(0, e.path().stem().string().find('-'));
      const std::string comm = ReadText(fs::path("/proc") / std::to_string(pid) / "comm");
      if (comm.substr(0, comm.find('\n')) != daemon) continue;
      kill(pid, SIGTERM);
      for (int i = 0; i < 50 && kill(pid, 0) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      kill(pid, SIGKILL);
    }
    fs::remove_all(dir, ec);
  }

  static void RemoveStale() {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::temp_directory_path(), ec)) {
      const std::string name = e.path().filename().string(), pid = name.substr(std::min(name.size(), size_t{15}));
      if (name.rfind("flotilla-slurm-", 0) == 0 && !pid.empty() && pid.find_first_not_of("0123456789") == std::string::npos) {
        Stop(e.path());
      }
    }
  }

  fs::path dir_;
  const NetnsLab* lab_ = nullptr;
  std::vector<Node> nodes_;
  bool made_ = false;
  std::string error_;
};

}  // namespace flotilla::swarm_testing
