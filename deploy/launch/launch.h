// The stages of one run (deploy/launch/run_once.h) and the state they
// share. Private to deploy/launch: the launcher's own seams, each stage a
// file (prepare.cc, start.cc, watch.cc, stop.cc, run_once.cc).
#pragma once

#include <atomic>
#include <filesystem>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "deploy/io/hosts_io.h"
#include "deploy/io/run_plan.h"
#include "deploy/launch/domain_lease.h"
#include "deploy/launch/process_group.h"
#include "deploy/launch/remote_host.h"
#include "deploy/launch/restart_schedule.h"
#include "deploy/launch/run_args.h"
#include "deploy/launch/run_observer.h"
#include "deploy/launch/world_process.h"
#include "idl/bus.h"
#include "idl/control_auth.h"

namespace flotilla::deploy::launch {

namespace fs = std::filesystem;

// What the stages of a run share.
struct Launch {
  const SimSetup* setup = nullptr;
  std::string name;
  fs::path world_bin, agent_bin, monitor_bin, dds_config;
  fs::path run_dir, plan_path;
  std::optional<DomainLease> lease;
  uint32_t domain = 0, run_id = 0;
  int hosts = 0, max_yield = 0;  // hosts: agent processes
  std::vector<std::string> world_dds, agent_dds;  // --dds-config arguments (hub discovery)
  WorldProcess world;  // a child of the group, or a remote host's
  int monitor = -1;    // the monitor's index in the group (dashboard, recording), -1 if none or remote
  int monitor_remote = -1;  // the remote host (in `remotes`) that runs it, -1 if none
  int dashboard_port = 0, dashboard_remote_port = 0;  // a remote dashboard's, forwarded over ssh
  int agents_from = 1;
  fs::path recording;  // empty: not recorded
  std::string dashboard_url;
  bus::ControlKey control_key{};
  std::optional<bus::SecurityFiles> security;  // the launcher's, in a secure run
  pb::RunPlan plan;
  // Over several hosts (--hosts): where each host's agents are, and the
  // sessions with the remote ones. Alone, every process is local.
  std::optional<HostsFile> machines;
  std::vector<Placement> placement;
  int local_host = -1;                       // the launcher's in `machines`
  int local_first = 0, local_processes = 0;  // the agent processes this launcher starts
  std::vector<std::string> remote_dds;       // per host: its agents' Cyclone configuration
  std::string remote_world_dds;              // the world's, on a remote world host
  std::vector<std::string> remote_observer_dds;  // a remote monitor's, one per observer index
  std::vector<RemoteHost> remotes;
  Status files_lost = Status::Ok();  // the first file a host sent that could not be written here
  // Swarm.restart "fresh": the local agents' command lines, to start again.
  std::map<std::string, std::vector<std::string>> agent_argv;
  RestartSchedule restarts;
};

struct Watched {
  std::vector<std::string> early;  // processes that ended before the world
  bool startup_failed = false;
  bool clock_ran = false;
  bool wall_limited = false;  // stopped because --wall-limit passed
};

// Shared by the stages (launch.cc).
// Whether child `child` of the group is a remote host's ssh session.
bool IsSession(const Launch& l, int child);
// processes.txt: every process's name and pid, as they start.
void WriteProcessList(const Launch& l, const ProcessGroup& group);
// The last line of a log, for what a process last said.
std::string LastLogLine(const fs::path& log_path);

// prepare.cc: everything before a process starts; the exit code of what
// stopped it, or kExitDone. Then what the run will be, on `out`.
int Prepare(const RunArgs& a, Launch& l, std::ostream& err);
void Announce(const RunArgs& a, const Launch& l, std::ostream& out);
// start.cc: the monitor, the world, the agents (in waves), the remote
// hosts' supervisors; then the dashboard's URL.
Status StartProcesses(const RunArgs& a, Launch& l, ProcessGroup& group, const std::atomic<bool>& interrupted);
StatusOr<std::string> WaitForDashboard(Launch& l, ProcessGroup& group);
// watch.cc: until the world ends.
Watched Watch(const RunArgs& a, Launch& l, ProcessGroup& group, RunObserver& observer,
              const std::atomic<bool>& interrupted, std::ostream& out, std::ostream& err);
// stop.cc: the agents on every host, then the monitor.
void StopAgents(Launch& l, ProcessGroup& group);
void StopMonitor(const RunArgs& a, Launch& l, ProcessGroup& group, const std::atomic<bool>& interrupted,
                 std::ostream& out);

}  // namespace flotilla::deploy::launch
