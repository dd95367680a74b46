#include <arpa/inet.h>
#include <google/protobuf/text_format.h>
#include <netinet/in.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <thread>
#include <tuple>

#include "deploy/io/atomic_file.h"
#include "deploy/launch/dds_config.h"
#include "deploy/launch/domain_lease.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/interrupt.h"
#include "deploy/launch/process_group.h"
#include "deploy/launch/program_dir.h"
#include "deploy/launch/host_limits.h"
#include "deploy/io/hosts_io.h"
#include "deploy/launch/remote_host.h"
#include "deploy/launch/restart_schedule.h"
#include "deploy/launch/version.h"
#include "deploy/launch/world_process.h"
#include "deploy/launch/run_observer.h"
#include "idl/control_auth.h"
#include "deploy/io/run_plan.h"
#include "deploy/report/delay_honesty.h"
#include "deploy/launch/run_security.h"
#include "deploy/launch/spawn_pacing.h"
#include "deploy/report/run_summary.h"
#include "deploy/launch/launch.h"

namespace flotilla::deploy::launch {

namespace {

bool PortFree(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return false;
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<uint16_t>(port));
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0;
  close(fd);
  return ok;
}

// A loopback port nobody listens on now (the kernel's pick).
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof sa;
  int port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len) == 0) {
    port = ntohs(sa.sin_port);
  }
  close(fd);
  return port;
}

void AddFile(const std::string& path, const std::string& content, bool secret, pb::HostLaunch& launch) {
  pb::HostFile* f = launch.add_file();
  f->set_path(path);
  f->set_content(content);
  f->set_secret(secret);
}

// A file of the run folder, for a remote host.
Status AddRunFile(const Launch& l, const std::string& path, bool secret, pb::HostLaunch& launch) {
  std::ifstream in(l.run_dir / path, std::ios::binary);
  if (!in) return Status::NotFound((l.run_dir / path).string() + " is missing");
  std::ostringstream text;
  text << in.rdbuf();
  AddFile(path, text.str(), secret, launch);
  return Status::Ok();
}

// What a remote host's supervisor is sent: the plan, its processes, its
// DDS configuration and, in a secure run, its agents' credentials; on the
// world's host the world's part too (its configuration, the control key,
// its credentials).
StatusOr<pb::HostLaunch> LaunchOf(const RunArgs& a, const Launch& l, const Placement& p) {
  pb::HostLaunch launch;
  launch.set_version(kFlotillaVersion);
  launch.set_host(l.machines->hosts[p.host].name);
  *launch.mutable_plan() = l.plan;
  launch.set_first_process(static_cast<uint32_t>(p.first_process));
  launch.set_processes(static_cast<uint32_t>(p.processes));
  launch.set_dds_config(l.remote_dds[p.host]);
  launch.set_log_level(a.log_level);
  const bool world = !l.machines->hosts[l.machines->world].local && p.host == l.machines->world;
  const bool monitor = (a.dashboard || a.record) && !l.machines->hosts[l.machines->monitor].local &&
                       p.host == l.machines->monitor;
  if (world) {
    launch.set_world(true);
    launch.set_world_dds_config(l.remote_world_dds);
  }
  if (monitor) {
    pb::MonitorLaunch* m = launch.mutable_monitor();
    m->set_record(a.record);
    m->set_record_links(a.record_links);
    m->set_web(a.dashboard);
    m->set_port(static_cast<uint32_t>(l.dashboard_remote_port));
    m->set_require_token(a.require_token);
    for (int k = 1; k <= kObserverSlots; ++k) AddFile(ObserverConfigName(k), l.remote_observer_dds[k - 1], false, launch);
  }
  if (world || monitor) {
    if (Status st = AddRunFile(l, "control.key", true, launch); !st.ok()) return st;
  }
  if (!l.setup->swarm.security) return launch;
  std::vector<SecureProcess> roles;
  if (world) roles.push_back({SecureRole::kWorld, 0});
  if (monitor) roles.push_back({SecureRole::kMonitor, 0});
  for (int h = p.first_process; h < p.first_process + p.processes; ++h) roles.push_back({SecureRole::kAgent, h});
  std::vector<std::pair<std::string, bool>> files = {{"ca.pem", false}, {"governance.p7s", false}};
  for (const SecureProcess& role : roles) {
    const std::string name = SecureName(role);
    files.insert(files.end(), {{name + ".pem", false}, {name + ".key.pem", true}, {name + ".permissions.p7s", false}});
  }
  for (const auto& [name, secret] : files) {
    if (Status st = AddRunFile(l, "security/" + name, secret, launch); !st.ok()) return st;
  }
  return launch;
}

// A remote host's supervisor over ssh, its ssh session's output in
// host-NAME.log.
Status StartRemote(const RunArgs& a, Launch& l, ProcessGroup& group, const Placement& p) {
  const HostSpec& h = l.machines->hosts[p.host];
  auto launch = LaunchOf(a, l, p);
  if (!launch.ok()) return launch.status();
  const std::string forward = launch->has_monitor() && launch->monitor().web()
                                  ? "127.0.0.1:" + std::to_string(l.dashboard_port) + ":127.0.0.1:" +
                                        std::to_string(l.dashboard_remote_port)
                                  : "";
  auto r = RemoteHost::Start(group, h, *launch, l.run_dir, forward);
  if (!r.ok()) return r.status();
  l.remotes.push_back(std::move(r).value());
  return Status::Ok();
}

int RemoteIndex(const Launch& l, int host) {
  for (size_t i = 0; i < l.remotes.size(); ++i) {
    if (l.remotes[i].name() == l.machines->hosts[host].name) return static_cast<int>(i);
  }
  return -1;
}

// A remote monitor's host first (the recording starts with the run), then
// a remote world's (its agents wait for it); one session if one host runs
// both. Its dashboard's port there is forwarded from a free one here.
Status StartRemoteRoles(const RunArgs& a, Launch& l, ProcessGroup& group) {
  if (!l.machines) return Status::Ok();
  const int monitor = l.machines->monitor, world = l.machines->world;
  if ((a.dashboard || a.record) && !l.machines->hosts[monitor].local) {
    if (a.dashboard) {
      const int asked = a.dashboard_port;
      l.dashboard_port = asked == 0 || (asked == kDefaultDashboardPort && !PortFree(asked)) ? FreePort() : asked;
      l.dashboard_remote_port = asked == 0 ? l.dashboard_port : asked;
    }
    if (Status st = StartRemote(a, l, group, l.placement[monitor]); !st.ok()) return st;
    l.monitor_remote = static_cast<int>(l.remotes.size()) - 1;
    l.recording = a.record ? l.run_dir / "recording.mcap" : fs::path();
  }
  if (!l.machines->hosts[world].local) {
    if (RemoteIndex(l, world) < 0) {
      if (Status st = StartRemote(a, l, group, l.placement[world]); !st.ok()) return st;
    }
    l.world = WorldProcess::Remote(RemoteIndex(l, world));
  }
  return Status::Ok();
}

// Every other remote host with agents.
Status StartRemotes(const RunArgs& a, Launch& l, ProcessGroup& group) {
  if (!l.machines) return Status::Ok();
  for (const Placement& p : l.placement) {
    const HostSpec& h = l.machines->hosts[p.host];
    if (h.local || p.processes == 0 || RemoteIndex(l, p.host) >= 0) continue;
    if (Status st = StartRemote(a, l, group, p); !st.ok()) return st;
  }
  return Status::Ok();
}

// The dashboard's URL, once the monitor listens (it writes monitor.url).
// On a remote monitor's host, the URL its host said, at the port forwarded here.
StatusOr<std::string> WaitForRemoteDashboard(Launch& l, ProcessGroup& group) {
  RemoteHost& r = l.remotes[l.monitor_remote];
  for (int i = 0; i < 300 && r.dashboard_url().empty(); ++i) {
    r.Poll();
    group.Reap();
    if (r.lost() || group.children()[r.ssh_index()].exited || (r.monitor() && r.monitor()->ended)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::string url = r.dashboard_url();
  const std::string there = "127.0.0.1:" + std::to_string(l.dashboard_remote_port);
  if (url.empty() || url.find(there) == std::string::npos) {
    return Status::Unavailable("the dashboard did not start on host " + r.name() + "; see " +
                               (l.run_dir / ("host-" + r.name() + ".log")).string() + " (and monitor.log at the end)");
  }
  url.replace(url.find(there), there.size(), "127.0.0.1:" + std::to_string(l.dashboard_port));
  return url;
}

}  // namespace

// The world first, the dashboard (if asked) beside it, then the agents in
// waves: discovery is O(N^2) packets, and a burst overflows socket buffers.
Status StartProcesses(const RunArgs& a, Launch& l, ProcessGroup& group, const std::atomic<bool>& interrupted) {
  auto spawn = [&](const std::string& name, const std::vector<std::string>& argv) -> StatusOr<int> {
    return group.Spawn(name, argv, (l.run_dir / (name + ".log")).string());
  };
  // The monitor first (the recording starts with the run), then the world;
  // on their hosts, if those are remote.
  if (Status st = StartRemoteRoles(a, l, group); !st.ok()) return st;
  if ((a.dashboard || a.record) && l.monitor_remote < 0) {
    std::vector<std::string> argv = {l.monitor_bin.string(), l.run_dir.string(), "--log-level", "info"};
    if (a.dashboard) {
      // The default port, or any free one; a port asked for must be free.
      const int asked = a.dashboard_port;
      const int port = asked == kDefaultDashboardPort && !PortFree(asked) ? 0 : asked;
      argv.insert(argv.end(), {"--listen", "127.0.0.1:" + std::to_string(port)});
      if (a.require_token) argv.push_back("--require-token");
    } else {
      argv.push_back("--no-web");
    }
    if (a.record) {
      l.recording = l.run_dir / "recording.mcap";
      argv.insert(argv.end(), {"--record", l.recording.string()});
      if (a.record_links) argv.push_back("--record-links");
    }
    auto m = spawn("monitor", argv);
    if (!m.ok()) return m.status();
    l.monitor = *m;
  }
  if (!l.world.remote()) {
    std::vector<std::string> world = {l.world_bin.string(), "--plan", l.plan_path.string(), "--log-level", a.log_level};
    world.insert(world.end(), l.world_dds.begin(), l.world_dds.end());
    auto w = spawn("world", world);
    if (!w.ok()) return w.status();
    l.world = WorldProcess::Local(*w);
  }
  l.agents_from = static_cast<int>(group.children().size());
  for (int h = l.local_first; h < l.local_first + l.local_processes; ++h) {
    if (interrupted.load()) return Status::Cancelled("interrupted while starting the agents");
    PaceSpawn(h - l.local_first);
    std::vector<std::string> argv = {l.agent_bin.string(), "--plan",      l.plan_path.string(), "--host",
                                     std::to_string(h),    "--log-level", a.log_level};
    argv.insert(argv.end(), l.agent_dds.begin(), l.agent_dds.end());
    if (auto r = spawn("agent-" + std::to_string(h), argv); !r.ok()) return r.status();
    l.agent_argv["agent-" + std::to_string(h)] = argv;
  }
  if (Status st = StartRemotes(a, l, group); !st.ok()) return st;
  WriteProcessList(l, group);
  return Status::Ok();
}

StatusOr<std::string> WaitForDashboard(Launch& l, ProcessGroup& group) {
  if (l.monitor_remote >= 0) return WaitForRemoteDashboard(l, group);
  const fs::path file = l.run_dir / "monitor.url";
  for (int i = 0; i < 100; ++i) {
    std::ifstream in(file);
    std::string url;
    if (in && std::getline(in, url) && !url.empty()) return url;
    group.Reap();
    if (group.children()[l.monitor].exited) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const std::string last = LastLogLine(l.run_dir / "monitor.log");
  return Status::Unavailable("the dashboard did not start" + (last.empty() ? std::string() : ": " + last));
}

}  // namespace flotilla::deploy::launch
