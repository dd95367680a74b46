// The launcher's side of a host reached over ssh or srun (deploy/io/hosts_io.h):
// the check before anything starts (is it there, with flotilla, of this
// version), and the session with its supervisor (`flotilla host`,
// deploy/launch/host_stream.h) while the run lasts.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "deploy/launch/host_stream.h"
#include "deploy/io/hosts_io.h"
#include "deploy/launch/process_group.h"
#include "deploy/launch/received_files.h"
#include "flotilla.pb.h"

namespace flotilla::deploy {

// ssh's command line that runs `command` (plain words) on `host`: never a
// password prompt (BatchMode), no terminal, the hosts file's options.
std::vector<std::string> SshArgv(const HostSpec& host, const std::vector<std::string>& command);
// The command line that runs `command` on a remote host: srun's for a node
// of the launcher's Slurm allocation (deploy/launch/slurm_hosts.h), ssh's
// otherwise.
std::vector<std::string> ReachArgv(const HostSpec& host, const std::vector<std::string>& command);
// The flotilla program on a host: its install_dir's, or the launcher's own.
std::string RemoteFlotilla(const HostSpec& host);

// Asks every ssh host at once for `flotilla --version`; the first that
// cannot be reached (ssh's own words), has no flotilla, or another version
// fails the run, named. At most `timeout_s` in all.
Status CheckHostsReady(const std::vector<HostSpec>& hosts, double timeout_s);

// One host's supervisor, over an ssh process of the launcher's group.
class RemoteHost {
 public:
  // Starts ssh and sends the launch; ssh's stderr (and the supervisor's
  // log) goes to `run_dir`/host-NAME.log, the files the host sends back
  // into `run_dir`.
  // `forward`: ssh's -L (LOCAL:HOST:PORT) for a monitor's dashboard, or empty.
  static StatusOr<RemoteHost> Start(ProcessGroup& group, const HostSpec& host, const pb::HostLaunch& launch,
                                    const std::filesystem::path& run_dir, const std::string& forward = "");
  RemoteHost(RemoteHost&& other) noexcept;
  RemoteHost& operator=(RemoteHost&&) = delete;
  RemoteHost(const RemoteHost&) = delete;
  ~RemoteHost();

  // What the host said since the last call (agents, and the world on the
  // world's host, started and ended).
  std::vector<HostEvent> Poll();
  // No more to say: the host stops its agents and sends its files.
  void Stop();
  // After Stop: the host's files into the run folder, until it says it is
  // done, or `idle_s` passes without a byte from it (a recording of
  // gigabytes takes what the network takes). Returns the names written.
  StatusOr<std::vector<std::string>> Collect(double idle_s);

  const std::string& name() const { return name_; }
  int ssh_index() const { return ssh_; }
  int processes() const { return processes_; }
  // Every agent process the host started (a restarted one again), in order.
  struct Agent {
    std::string name;
    int pid = 0;
    bool ended = false;
    int exit_code = -1, signal = 0;
  };
  const std::vector<Agent>& agents() const { return agents_; }
  // The run's world, on the host that runs it (HostLaunch.world): null
  // until the host said it started.
  bool runs_world() const { return runs_world_; }
  const Agent* world() const { return world_.name.empty() ? nullptr : &world_; }
  // The same for the run's monitor (HostLaunch.monitor), and its
  // dashboard's URL on that host once it said it (empty until then).
  bool runs_monitor() const { return runs_monitor_; }
  const Agent* monitor() const { return monitor_.name.empty() ? nullptr : &monitor_; }
  const std::string& dashboard_url() const { return dashboard_url_; }
  // A role (the world, the monitor) this host runs: what it said of it.
  bool IsRole(const std::string& name) const {
    return (runs_world_ && name == kWorldName) || (runs_monitor_ && name == kMonitorName);
  }
  int running() const;  // started and not ended
  bool all_started() const { return static_cast<int>(agents_.size()) >= processes_; }
  bool lost() const { return lost_; }  // its session broke (ssh ended, or said nonsense)

 private:
  RemoteHost(std::string name, int ssh, const pb::HostLaunch& launch, const std::filesystem::path& run_dir,
             ProcessGroup::Pipes pipes);
  // Reads what is there within `wait_ms`; false once the stream ended.
  bool ReadSome(int wait_ms, std::vector<HostEvent>& out);

  std::string name_;
  int ssh_ = -1;
  int processes_ = 0;
  bool runs_world_ = false, runs_monitor_ = false;
  Agent world_, monitor_;
  std::string dashboard_url_;
  int first_ = 0;  // its first agent process
  int to_ = -1, from_ = -1;
  HostStreamReader reader_;
  void Take(HostEvent& e, std::vector<HostEvent>* ended);

  std::vector<Agent> agents_;
  ReceivedFiles files_;
  std::chrono::steady_clock::time_point last_heard_;
  bool done_ = false, lost_ = false;
};

}  // namespace flotilla::deploy
