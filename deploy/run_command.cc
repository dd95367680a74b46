#include "deploy/run_command.h"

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

#include "deploy/atomic_file.h"
#include "deploy/cli_checks.h"
#include "deploy/dds_config.h"
#include "deploy/domain_lease.h"
#include "deploy/exit_code.h"
#include "deploy/interrupt.h"
#include "deploy/process_group.h"
#include "deploy/program_dir.h"
#include "deploy/host_limits.h"
#include "deploy/hosts_io.h"
#include "deploy/remote_host.h"
#include "deploy/restart_schedule.h"
#include "deploy/version.h"
#include "deploy/world_process.h"
#include "deploy/run_observer.h"
#include "idl/control_auth.h"
#include "deploy/run_plan.h"
#include "deploy/delay_honesty.h"
#include "deploy/run_security.h"
#include "deploy/run_study.h"
#include "deploy/run_summary.h"

namespace flotilla::deploy {

namespace fs = std::filesystem;

CLI::App* AddRunCommand(CLI::App& app, RunArgs& a) {
  CLI::App* cmd = app.add_subcommand("run", "Run a scenario as a swarm of processes over Cyclone DDS");
  SimOverrides& o = a.overrides;
  cmd->add_option("scenario", a.scenario_path, "Scenario file (.textproto); flags override its fields")->required();
  cmd->add_option("--out", a.out_dir, "Run folder (default runs/<scenario>-<date>-<time>)");
  cmd->add_option("--modules", o.modules, "Robots in the swarm");
  cmd->add_option("--seed", o.seed, "Seed of the world's encounters and the robots' draws");
  cmd->add_option("--algo", o.algorithm, "Synthesize with this algorithm (singleton, linchpin, gs, rgs)");
  cmd->add_option("--smax", o.smax, "S_max for gs and rgs");
  cmd->add_option("--rtf", o.real_time_factor,
                  "Real-time factor: simulated seconds per wall second. The bus's own latency (about 2 ms p99) is "
                  "multiplied by it: keep factor x 2 ms below a tenth of the smallest --link-delay (warned otherwise), "
                  "or use --virtual-time, where delays are exact");
  cmd->add_option("--robots-per-process", o.robots_per_process, "Robots hosted by each agent process (scaling mode if > 1)");
  cmd->add_option("--domain", o.domain_id, "DDS domain id (default: a free one in 60..101 is leased)");
  cmd->add_option("--discovery", o.discovery, "all (every process finds every other), hub (only the world; O(N)) or auto (hub above 32 processes)");
  cmd->add_option("--target-yield", o.target_yield, "Stop at this yield (default: the most the living robots allow)");
  cmd->add_option("--time-limit", o.time_limit_s, "Stop after this many simulated seconds");
  cmd->add_option("--pose-rate", o.pose_rate_hz, "Spatial worlds: poses written per wall second (default 10)");
  cmd->add_option("--discovery-timeout", o.discovery_timeout_s,
                  "Wall seconds the world waits for every robot before the clock starts (default 60)");
  cmd->add_flag_callback("--virtual-time", [&o] { o.virtual_time = true; },
                         "Virtual time (swarm.time \"virtual\"): the world grants time to the processes round by "
                         "round; link delays are exact, --rtf does not apply, and a run is a function of its seed");
  cmd->add_option("--restart", o.restart,
                  "A robot process that dies mid-run: never (default: its robots stay given up) or fresh (started "
                  "again by its host, its robots back with their initial labels; real time only)")
      ->check(CLI::IsMember({"never", "fresh"}));
  cmd->add_flag_callback("--secure", [&o] { o.secure = true; },
                         "DDS Security: a certificate authority for the run, an identity and permissions per process; "
                         "only the run's processes join its domain, payloads encrypted (swarm.security)");
  cmd->add_option("--wall-limit", a.wall_limit_s, "Stop after this many wall seconds (exit 1: the run's condition not met)")
      ->check(AtLeast(0));
  cmd->add_option("--encounter-rate", o.encounter_rate_hz, "Encounters per simulated second, whole swarm");
  cmd->add_option("--link-delay", o.link_delay, "Per-hop delay: S, const:S, uniform:LO,HI, normal:M,SD, exp:M, samples:FILE");
  cmd->add_option("--runs", o.runs,
                  "A study: this many runs, one after another, each its own processes and run folder under --out "
                  "(seeds seed, seed+1, ...); study.csv and study.json sum them up");
  cmd->add_option("--sweep", a.sweep,
                  "A study at each value: KEY=V1,V2,... with KEY link.delay, link.loss, link.duplication, "
                  "link.reordering, link.rate or encounter_rate (as flotilla sim --sweep; --runs at each)");
  cmd->add_flag("--compare-agents", a.compare_agents,
               "A study: run the in-process agent level on each value too, seeded as the process runs, its figures "
               "beside theirs (study.csv rows of level \"agents\")");
  cmd->add_flag("--resume", a.resume,
                "A study: keep the runs an earlier study left in --out that ended under the plan this one gives "
                "them (an interrupted study, or more runs or values), and run only the rest");
  cmd->add_option("--loss", o.loss, "Probability a link message is lost");
  cmd->add_option("--duplication", o.duplication, "Probability a link message arrives twice");
  cmd->add_option("--reordering", o.reordering, "Probability a link message is overtaken");
  cmd->add_option("--link-rate", o.link_rate_hz, "Link messages per second per connector (0: no limit)");
  cmd->add_option("--unlink-rate", o.unlink_rate_hz, "Unlink attempts per bond per second");
  cmd->add_option("--retry", o.retry_s, "Retransmission interval, simulated seconds");
  cmd->add_option("--latch-timeout", o.latch_timeout_s, "Simulated seconds a contact may wait for both robots");
  cmd->add_option("--protocol", o.protocol,
                  "plain (default) or locked (links wait for quiescent sub-assemblies: no stale-label firings)");
  cmd->add_flag("--dashboard{" + std::to_string(kDefaultDashboardPort) + "}", a.dashboard_flag,
                "Start the live dashboard with the run and print its URL (--dashboard=PORT; default " +
                    std::to_string(kDefaultDashboardPort) + ", or any free port if that one is taken; 0: any free port)")
      ->check(Within(0, 65535));
  cmd->add_flag("--require-token", a.require_token, "The dashboard asks for its printed token even on loopback");
  cmd->add_flag("!--no-record", a.record, "Do not record the run (recording.mcap in the run folder)");
  cmd->add_flag("--record-links", a.record_links, "Record every link message too (many)");
  cmd->add_option("--hosts", a.hosts_path,
                  "Run over several hosts (a hosts file, deploy/hosts/*.textproto): the world and the monitor on their hosts (world_host, monitor_host), "
                  "the agents placed on the hosts and started over ssh, every file collected into the run folder");
  cmd->add_option("--dds-config", a.dds_config, "Cyclone DDS configuration (default: cyclonedds.xml beside flotilla)");
  cmd->add_option("--process-log-level", a.log_level, "Log level of the world and agent processes")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  cmd->add_option("--format", a.format, "What to print at the end")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  cmd->callback([cmd, &a] {
    a.dashboard = cmd->count("--dashboard") > 0;
    if (a.require_token && !a.dashboard) throw CLI::ValidationError("--require-token", "is for --dashboard");
    if (a.dashboard) a.dashboard_port = std::stoi(a.dashboard_flag);  // a whole number in range (Within)
  });
  return cmd;
}

namespace {

std::string Stamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}

std::string Slug(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
  return out.empty() ? "run" : out;
}

constexpr int kSpawnWave = 10;      // agent processes started together
constexpr int kSpawnPauseMs = 300;  // between waves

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

bool IsSession(const Launch& l, int child) {
  for (const RemoteHost& r : l.remotes) {
    if (r.ssh_index() == child) return true;
  }
  return false;
}

Status FindPrograms(const RunArgs& a, Launch& l) {
  const fs::path dir = ProgramDir();
  l.world_bin = dir / "flotilla-world";
  l.agent_bin = dir / "flotilla-agent";
  l.monitor_bin = dir / "flotilla-monitor";
  std::vector<fs::path> need = {l.world_bin, l.agent_bin};
  if (a.dashboard) need.push_back(l.monitor_bin);
  for (const fs::path& p : need) {
    if (access(p.c_str(), X_OK) != 0) return Status::NotFound(p.string() + " is missing: build every target");
  }
  l.dds_config = a.dds_config.empty() ? dir / "cyclonedds.xml" : fs::path(a.dds_config);
  if (!fs::exists(l.dds_config)) return Status::NotFound(l.dds_config.string() + ": no such DDS configuration");
  return Status::Ok();
}

// The run folder: fresh, or empty of any earlier run.
Status MakeRunFolder(const RunArgs& a, Launch& l) {
  const SimSetup& s = *l.setup;
  l.name = s.name.empty() ? fs::path(a.scenario_path).stem().string() : s.name;
  l.run_dir = fs::absolute(a.out_dir.empty() ? fs::path("runs") / (Slug(l.name) + "-" + Stamp()) : fs::path(a.out_dir));
  if (fs::exists(l.run_dir / "plan.textproto") || fs::exists(l.run_dir / "summary.json")) {
    return Status::FailedPrecondition(l.run_dir.string() + " already holds a run: give another --out");
  }
  std::error_code ec;
  fs::create_directories(l.run_dir, ec);
  if (ec) return Status::Unavailable("cannot create " + l.run_dir.string() + ": " + ec.message());
  return Status::Ok();
}

// Over several hosts: the hosts file, the robots placed, and every remote
// host asked whether it is there with this flotilla, before anything starts.
Status PlaceOnHosts(const RunArgs& a, Launch& l) {
  const SimSetup& s = *l.setup;
  const int k = s.swarm.robots_per_process;
  l.hosts = (s.agent.modules + k - 1) / k;
  l.local_first = 0;
  l.local_processes = l.hosts;
  l.restarts = RestartSchedule(s.swarm.restart, s.swarm.liveliness_lease_s);
  if (a.hosts_path.empty()) return Status::Ok();
  auto machines = LoadHosts(a.hosts_path);
  if (!machines.ok()) return machines.status();
  // The launcher's own observer binds the local host's address; the world
  // and the monitor may run on any host.
  for (size_t i = 0; i < machines->hosts.size(); ++i) {
    if (machines->hosts[i].local) l.local_host = static_cast<int>(i);
  }
  if (l.local_host < 0) {
    return Status::InvalidArgument(a.hosts_path +
                                   ": no host is the launcher's own (local {}): its address is where the launcher "
                                   "meets the swarm");
  }
  auto placement = PlaceRobots(*machines, s.agent.modules, k);
  if (!placement.ok()) return placement.status();
  l.local_processes = 0;
  for (const Placement& p : *placement) {
    if (machines->hosts[p.host].local) {
      l.local_first = p.first_process;
      l.local_processes = p.processes;
    }
  }
  l.machines = std::move(machines).value();
  l.placement = std::move(placement).value();
  return CheckHostsReady(l.machines->hosts, 30);
}

// DDS Security: the run's credentials (deploy/run_security.h), and the
// launcher's own for its observer.
Status WriteSecurity(Launch& l) {
  const fs::path dir = l.run_dir / "security";
  if (Status st = WriteRunSecurity(dir.string(), {l.domain, l.run_id, l.hosts}); !st.ok()) return st;
  auto mine = SecurityFilesOf(dir.string(), {SecureRole::kLauncher, 0});
  if (!mine.ok()) return mine.status();
  l.security = *mine;
  return Status::Ok();
}

// A domain of its own (or the one asked for), and the plan every process reads.
Status LeaseAndPlan(const RunArgs& a, Launch& l) {
  const SimSetup& s = *l.setup;
  l.domain = s.swarm.domain_id;
  if (l.domain == 0) {
    auto lease = DomainLease::Acquire();
    if (!lease.ok()) return lease.status();
    l.lease.emplace(std::move(lease).value());
    l.domain = l.lease->id();
  } else if (Status st = CheckDiscoveryPort(l.domain); !st.ok()) {
    return st;
  }
  l.run_id = NewRunId();
  l.plan = MakeRunPlan(s, l.run_id, l.domain, l.run_dir.string());
  if (a.dashboard || a.record) l.plan.set_observers(1);
  std::string text;
  google::protobuf::TextFormat::PrintToString(l.plan, &text);
  l.plan_path = l.run_dir / "plan.textproto";
  l.max_yield = s.agent.modules / s.target.size();
  if (Status st = WriteFileAtomically(l.plan_path.string(),
                                      "# The resolved plan of this run (idl/flotilla.proto RunPlan), from " +
                                          a.scenario_path + "\n" + text);
      !st.ok()) {
    return st;
  }
  // The key run controls are signed with (idl/control_auth.h): the world,
  // the launcher and a monitor of this folder read it; nothing else.
  auto key = bus::NewControlKey();
  if (!key.ok()) return key.status();
  l.control_key = *key;
  if (Status st = WriteFileAtomically((l.run_dir / "control.key").string(), bus::ControlKeyText(*key),
                                      FileAccess::kOwnerOnly);
      !st.ok()) {
    return st;
  }
  return s.swarm.security ? WriteSecurity(l) : Status::Ok();
}

// Every process, and the launcher's observer, on the shipped loopback
// configuration; under hub discovery each role its own (deploy/dds_config.h).
Status ConfigureDds(Launch& l) {
  setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(l.dds_config).string()).c_str(), 1);
  if (!l.setup->swarm.hub) return Status::Ok();
  const int d = static_cast<int>(l.domain);
  // Over several hosts every process binds its host's address and peers
  // with the world's host and the monitor's (where the observer indexes
  // are; the launcher's own observer peers only the world), and the
  // launcher's at those indexes: a late `flotilla monitor RUN_DIR` here.
  HubNetwork here;
  if (l.machines) {
    const std::string& hub = l.machines->hosts[l.machines->world].address;
    const std::string& mine = l.machines->hosts[l.local_host].address;
    const std::string& observers = l.machines->hosts[l.machines->monitor].address;
    here = {mine, hub, observers, mine};
    for (const HostSpec& h : l.machines->hosts) {
      l.remote_dds.push_back(HubConfig(HubRole::kAgent, d, 1, {h.address, hub, observers, mine}));
    }
    l.remote_world_dds = HubConfig(HubRole::kWorld, d, 1, {hub, hub, observers});
    for (int k = 1; k <= kObserverSlots; ++k) {
      l.remote_observer_dds.push_back(HubConfig(HubRole::kObserver, d, k, {observers, hub, observers}));
    }
  }
  const fs::path world = l.run_dir / "dds-world.xml", agent = l.run_dir / "dds-agent.xml";
  if (Status st = WriteFileAtomically(world.string(), HubConfig(HubRole::kWorld, d, 1, here)); !st.ok()) return st;
  if (Status st = WriteFileAtomically(agent.string(), HubConfig(HubRole::kAgent, d, 1, here)); !st.ok()) return st;
  for (int k = 1; k <= kObserverSlots; ++k) {
    const fs::path p = l.run_dir / ObserverConfigName(k);
    if (Status st = WriteFileAtomically(p.string(), HubConfig(HubRole::kObserver, d, k, here)); !st.ok()) return st;
  }
  l.world_dds = {"--dds-config", world.string()};
  l.agent_dds = {"--dds-config", agent.string()};
  setenv("CYCLONEDDS_URI", ("file://" + agent.string()).c_str(), 1);
  return Status::Ok();
}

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

// Which process is which, for whoever wants to look (or to kill one): name,
// pid and, over several hosts, the host of a remote one.
void WriteProcessList(const Launch& l, const ProcessGroup& group) {
  std::string pids;
  for (const ProcessGroup::Child& c : group.children()) pids += c.name + " " + std::to_string(c.pid) + "\n";
  for (const RemoteHost& r : l.remotes) {
    for (const RemoteHost::Agent* role : {r.world(), r.monitor()}) {
      if (role) pids += role->name + " " + std::to_string(role->pid) + " " + r.name() + "\n";
    }
    for (const RemoteHost::Agent& e : r.agents()) pids += e.name + " " + std::to_string(e.pid) + " " + r.name() + "\n";
  }
  if (Status st = WriteFileAtomically((l.run_dir / "processes.txt").string(), pids); !st.ok()) {
    spdlog::warn("{}", st.message());
  }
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
    if (h > l.local_first && (h - l.local_first) % kSpawnWave == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(kSpawnPauseMs));
    }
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

// What a process said last in its log (its reason to end, mostly).
std::string LastLogLine(const fs::path& log_path) {
  std::ifstream log(log_path);
  std::string line, last;
  while (std::getline(log, line)) {
    if (!line.empty()) last = line;
  }
  return last;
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

struct Watched {
  std::vector<std::string> early;  // processes that ended before the world
  bool startup_failed = false;
  bool clock_ran = false;
  bool wall_limited = false;  // stopped because --wall-limit passed
};

// The yield against the run's stop target, and the most the robots alive
// allow where that is more (the dashboard says it the same way).
std::string YieldText(const flotilla_dds_WorldStatus& st, const Launch& l) {
  const uint32_t most = st.robots_alive / static_cast<uint32_t>(l.setup->target.size());
  return std::to_string(st.yield) + "/" + std::to_string(st.max_yield) +
         (st.state != 0 && most > st.max_yield ? " (max " + std::to_string(most) + ")" : "");
}

// Progress, interrupts, the world's end and early deaths, until the world ends.
Watched Watch(const RunArgs& a, Launch& l, ProcessGroup& group, RunObserver& observer,
              const std::atomic<bool>& interrupted, std::ostream& out, std::ostream& err) {
  Watched w;
  const auto started = std::chrono::steady_clock::now();
  auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(); };
  const bool tty = isatty(STDOUT_FILENO) != 0 && a.format == "text";
  bool stop_sent = false, clock_ran = false, monitor_said = false;
  std::optional<std::pair<std::string, std::chrono::steady_clock::time_point>> first_early;
  std::optional<std::chrono::steady_clock::time_point> stop_at;
  // A log (not a terminal) gets a line when the yield, its target or the
  // living robots change, and at least once a minute, so that a run that
  // is slow to finish still shows it is running.
  std::tuple<uint32_t, uint32_t, uint32_t> last_line{UINT32_MAX, 0, 0};
  double last_line_wall = 0;
  auto world_ended = [&] { return l.world.Of(group, l.remotes).exited; };
  auto stop = [&] {
    observer.Stop();
    l.world.Signal(group, l.remotes, SIGTERM);
    stop_sent = true;
    stop_at = std::chrono::steady_clock::now();
  };
  for (;;) {
    for (int i : group.Reap()) {
      const ProcessGroup::Child& c = group.children()[i];
      if (i == l.monitor) {
        spdlog::warn("the dashboard ended ({}); the run goes on", c.signal ? strsignal(c.signal) : "exit " + std::to_string(c.exit_code));
        continue;
      }
      if (IsSession(l, i)) {
        // A remote host's session lost: its agents are gone with it.
        if (world_ended()) continue;
        w.early.push_back(c.name);
        spdlog::warn("the ssh session of {} ended mid-run ({}); see {}", c.name,
                     c.signal ? std::string("signal ") + strsignal(c.signal) : "exit " + std::to_string(c.exit_code),
                     (l.run_dir / (c.name + ".log")).string());
        if (!clock_ran && !first_early) first_early = {c.name, std::chrono::steady_clock::now()};
        continue;
      }
      // An agent ends by itself only when the world's clock stops (exit 0).
      const bool world = !l.world.remote() && i == l.world.child();
      if (world || world_ended() || (c.signal == 0 && c.exit_code == kExitDone)) continue;
      w.early.push_back(c.name);
      spdlog::warn("{} ended early ({})", c.name,
                   c.signal ? std::string("signal ") + strsignal(c.signal) : "exit " + std::to_string(c.exit_code));
      // (Scheduled even before the observer has seen the clock run: a death
      // before the start fails the run first, a second after it.)
      if (l.restarts.Ended(c.name, std::chrono::steady_clock::now())) {
        spdlog::warn("{} starts again in {:.0f} s, its robots fresh", c.name, l.restarts.wait_s());
      }
      if (!clock_ran && !first_early) first_early = {c.name, std::chrono::steady_clock::now()};
    }
    bool started_more = false;
    for (const std::string& name : l.restarts.Due(std::chrono::steady_clock::now())) {
      if (world_ended()) break;
      auto r = group.Spawn(name, l.agent_argv.at(name), (l.run_dir / (name + ".log")).string());
      if (!r.ok()) spdlog::error("{} cannot start again: {}", name, r.status().message());
      started_more = true;
    }
    for (RemoteHost& r : l.remotes) {
      const size_t before = r.agents().size();
      const bool world_known = r.world() != nullptr;
      for (const HostEvent& e : r.Poll()) {
        if (r.IsRole(e.name)) continue;  // the world's end is the loop's; the monitor's is not a robot's
        if (world_ended() || (e.signal == 0 && e.exit_code == kExitDone)) continue;
        w.early.push_back(e.name);
        spdlog::warn("{} on host {} ended early ({})", e.name, r.name(),
                     e.signal ? std::string("signal ") + strsignal(e.signal) : "exit " + std::to_string(e.exit_code));
        if (!clock_ran && !first_early) first_early = {e.name, std::chrono::steady_clock::now()};
      }
      started_more |= r.agents().size() != before || (r.world() != nullptr) != world_known;
      if (r.monitor() && r.monitor()->ended && !monitor_said) {
        monitor_said = true;
        spdlog::warn("the monitor on host {} ended (exit {}); the run goes on", r.name(), r.monitor()->exit_code);
      }
    }
    if (started_more) WriteProcessList(l, group);
    // A process lost before the clock ran: the world would wait for it
    // until the discovery timeout, so the swarm cannot start; say so now.
    // (The world's status comes at 5 Hz: a death just after the start is
    // given a second to show that the clock did run.)
    if (first_early && !clock_ran && !stop_sent &&
        std::chrono::steady_clock::now() - first_early->second > std::chrono::seconds(1)) {
      err << "flotilla run: " << first_early->first << " failed before the run started; see "
          << (l.run_dir / (first_early->first + ".log")).string() << "\n";
      w.startup_failed = true;
      stop();
    }
    if (world_ended()) break;
    const auto st = observer.Poll();
    if (st && st->state >= bus::kRunning) clock_ran = true;
    // A stopped world's status is the report's to tell (a world that
    // refused to start stops without running).
    if (st && st->state != bus::kStopped) {
      const std::string state = st->state == bus::kPaused ? "  (paused)" : "";
      if (tty) {
        out << "\r  t " << Secs(static_cast<double>(st->sim_time_ns) * 1e-9) << "  yield " << YieldText(*st, l)
            << "  robots " << (st->state == 0 ? st->robots_discovered : st->robots_alive) << "/"
            << st->robots_expected << (st->state == 0 ? " discovered" : " alive") << "  links " << st->links
            << "  wall " << static_cast<int>(wall()) << " s" << state << "   " << std::flush;
      } else if (const auto line = std::make_tuple(st->yield, st->max_yield, st->robots_alive);
                 a.format == "text" && st->state != bus::kWaiting &&
                 (line != last_line || wall() - last_line_wall >= 60)) {
        last_line = line;
        last_line_wall = wall();
        out << "  t " << Secs(static_cast<double>(st->sim_time_ns) * 1e-9) << "  yield " << YieldText(*st, l)
            << "  robots alive " << st->robots_alive << "/" << st->robots_expected << "  links "
            << st->links << "\n"
            << std::flush;
      }
    }
    const bool over_time = a.wall_limit_s > 0 && wall() > a.wall_limit_s;
    if ((interrupted.load() || over_time) && !stop_sent) {
      w.wall_limited = over_time && !interrupted.load();
      if (w.wall_limited) err << "flotilla run: the wall-clock limit (" << a.wall_limit_s << " s) passed: stopping\n";
      stop();
    }
    if (stop_at && std::chrono::steady_clock::now() - *stop_at > std::chrono::seconds(10)) {
      l.world.Signal(group, l.remotes, SIGKILL);  // a world that does not stop
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (tty) out << "\n";
  w.clock_ran = clock_ran;
  const WorldProcess::State world = l.world.Of(group, l.remotes);
  if (world.session_lost) {
    const RemoteHost& r = l.remotes[l.world.host()];
    const fs::path log = l.run_dir / ("host-" + r.name() + ".log");
    const std::string said = LastLogLine(log);
    err << "flotilla run: the session with the world's host " << r.name() << " was lost" << (clock_ran ? " mid-run" : "")
        << (said.empty() ? "" : " (" + said + ")") << "; see " << log.string() << "\n";
  } else if (world.signal && clock_ran) {
    err << "flotilla run: the world died mid-run (" << strsignal(world.signal) << "); see "
        << (l.run_dir / "world.log").string() << (l.world.remote() ? " (sent back by its host)" : "") << "\n";
  }
  return w;
}

// Each remote host's files into the run folder, and its session ended
// with its supervisor (one that does not end is cut): the monitor's host's
// (`monitor_host`) or every other's.
void EndSessions(Launch& l, ProcessGroup& group, bool monitor_host) {
  std::vector<RemoteHost*> hosts;
  for (size_t i = 0; i < l.remotes.size(); ++i) {
    if ((static_cast<int>(i) == l.monitor_remote) == monitor_host) hosts.push_back(&l.remotes[i]);
  }
  for (RemoteHost* r : hosts) {
    r->Stop();
    auto files = r->Collect(30);
    if (files.ok()) continue;
    spdlog::warn("{}", files.status().message());
    if (files.status().code() == Status::Code::kDataLoss && l.files_lost.ok()) l.files_lost = files.status();
  }
  auto sessions_open = [&] {
    group.Reap();
    for (const RemoteHost* r : hosts) {
      if (!group.children()[r->ssh_index()].exited) return true;
    }
    return false;
  };
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (sessions_open() && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (const RemoteHost* r : hosts) group.Signal(r->ssh_index(), SIGTERM);
  const auto cut = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (sessions_open() && std::chrono::steady_clock::now() < cut) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

// The world stopped the clock; the agents follow, on every host. Those
// that do not are stopped; then each remote host sends its files.
void StopAgents(Launch& l, ProcessGroup& group) {
  // A world that died stops no clock, and the run is over: its agents are
  // stopped at once (alone, they would see it gone only after its lease
  // and their grace; before its clock ran they wait for a clock that never
  // comes). A world that stopped its clock is followed by its agents.
  const WorldProcess::State world = l.world.Of(group, l.remotes);
  const int wait_s = world.signal ? 0 : 10;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(wait_s);
  auto local_agent = [&](size_t i) { return i >= static_cast<size_t>(l.agents_from) && !IsSession(l, static_cast<int>(i)); };
  auto agents_running = [&] {
    group.Reap();
    bool any = false;
    for (RemoteHost& r : l.remotes) {
      r.Poll();
      any |= !r.lost() && (!r.all_started() || r.running() > 0);
    }
    for (size_t i = 0; i < group.children().size(); ++i) any |= local_agent(i) && !group.children()[i].exited;
    return any;
  };
  while (agents_running() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // A remote host stops what is left of its own when its input closes
  // (the monitor's, once the monitor has seen the end: StopMonitor).
  for (size_t i = 0; i < l.remotes.size(); ++i) {
    if (static_cast<int>(i) != l.monitor_remote) l.remotes[i].Stop();
  }
  if (agents_running()) {
    for (size_t i = 0; i < group.children().size(); ++i) {
      if (local_agent(i)) group.Signal(static_cast<int>(i), SIGTERM);
    }
    // An agent's orderly end waits (Cyclone's writer linger, 1 s) for what
    // a dead world never acknowledges; a secure one's teardown on a busy
    // machine took over 3 s.
    const auto grace = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (agents_running() && std::chrono::steady_clock::now() < grace) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    for (size_t i = 0; i < group.children().size(); ++i) {
      if (local_agent(i) && !group.children()[i].exited) group.Signal(static_cast<int>(i), SIGKILL);
    }
  }
  EndSessions(l, group, false);
}

// The same on the monitor's host: its session closes once the monitor has
// seen the end (the dashboard, on a terminal, until Ctrl-C), and the host
// stops it and sends its log and recording.
void StopRemoteMonitor(const RunArgs& a, Launch& l, ProcessGroup& group, const std::atomic<bool>& interrupted,
                       std::ostream& out) {
  const RemoteHost& r = l.remotes[l.monitor_remote];
  auto open = [&] {
    group.Reap();
    return !group.children()[r.ssh_index()].exited;
  };
  if (a.dashboard && isatty(STDIN_FILENO) && isatty(STDOUT_FILENO) && !interrupted.load() && open()) {
    out << "  the dashboard stays open at " << l.dashboard_url << " (on host " << r.name() << "); Ctrl-C closes it\n"
        << std::flush;
    while (!interrupted.load() && open()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  } else {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the world's last status reaches it
  }
  EndSessions(l, group, true);
}

// The monitor (dashboard, recording) sees the run's end, then closes the
// recording; on a terminal the dashboard stays until Ctrl-C.
void StopMonitor(const RunArgs& a, Launch& l, ProcessGroup& group, const std::atomic<bool>& interrupted,
                 std::ostream& out) {
  if (l.monitor_remote >= 0) return StopRemoteMonitor(a, l, group, interrupted, out);
  if (l.monitor < 0 || group.children()[l.monitor].exited) return;
  if (a.dashboard && isatty(STDIN_FILENO) && isatty(STDOUT_FILENO) && !interrupted.load()) {
    out << "  the dashboard stays open at " << l.dashboard_url << "; Ctrl-C closes it\n" << std::flush;
    while (!interrupted.load() && !group.children()[l.monitor].exited) {
      group.Reap();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  } else {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the world's last status reaches it
  }
  group.Signal(l.monitor, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  while (!group.children()[l.monitor].exited && std::chrono::steady_clock::now() < deadline) {
    group.Reap();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!group.children()[l.monitor].exited) {
    spdlog::warn("the monitor did not stop: killed (its recording is read back to its last whole chunk)");
    group.Signal(l.monitor, SIGKILL);
    group.WaitAll(5);
  }
}

// Every process's end: the launcher's children (not the ssh sessions) and
// each remote host's agents as it told them.
std::vector<ProcessEnd> ProcessEnds(const Launch& l, const ProcessGroup& group) {
  std::vector<ProcessEnd> out;
  for (size_t i = 0; i < group.children().size(); ++i) {
    const ProcessGroup::Child& c = group.children()[i];
    if (IsSession(l, static_cast<int>(i))) continue;
    out.push_back({c.name, l.machines ? l.machines->hosts[l.local_host].name : "", c.pid, c.exit_code, c.signal});
  }
  for (const RemoteHost& r : l.remotes) {
    if (r.runs_world()) {
      const WorldProcess::State w = l.world.Of(group, l.remotes);
      out.push_back({kWorldName, r.name(), w.pid, w.exit_code, w.signal});
    }
    if (const RemoteHost::Agent* m = r.monitor()) out.push_back({m->name, r.name(), m->pid, m->exit_code, m->signal});
    for (const RemoteHost::Agent& a : r.agents()) out.push_back({a.name, r.name(), a.pid, a.exit_code, a.signal});
  }
  return out;
}

nlohmann::json HostsJson(const Launch& l) {
  if (!l.machines) return nullptr;
  nlohmann::json hosts = nlohmann::json::array();
  for (const Placement& p : l.placement) {
    const HostSpec& h = l.machines->hosts[p.host];
    nlohmann::json j = {{"name", h.name},
                        {"address", h.address},
                        {"reach", h.local ? "local" : "ssh"},
                        {"first_process", p.first_process},
                        {"processes", p.processes},
                        {"first_robot", p.first_robot},
                        {"robots", p.robots},
                        {"world", p.host == l.machines->world},
                        {"monitor", p.host == l.machines->monitor}};
    for (const RemoteHost& r : l.remotes) {
      if (r.name() == h.name) j["session_lost"] = r.lost();
    }
    hosts.push_back(j);
  }
  return hosts;
}

int OutcomeCode(const Launch& l, const ProcessGroup& group, const Watched& w, bool interrupted) {
  const WorldProcess::State world = l.world.Of(group, l.remotes);
  // A world killed (or crashed) once its clock ran: the run died with it.
  int code = world.signal ? (w.clock_ran ? kExitWorldDied : kExitSwarmFailed) : ExitForWorld(world.exit_code);
  if (interrupted && code != kExitDone && code != kExitWorldDied) code = kExitInterrupted;
  // A wall limit is a stop condition not met, not an interrupt.
  if (w.wall_limited && code == kExitInterrupted) code = kExitRunFailed;
  if (w.startup_failed) code = kExitSwarmFailed;
  // A host's file (a recording) that this disk could not take.
  if (!l.files_lost.ok() && (code == kExitDone || code == kExitTargetLowered || code == kExitRunFailed)) {
    code = kExitNotWritten;
  }
  return code;
}

// Everything before a process starts: the programs, the hosts, this
// host's limits, the run folder, the domain and plan, the DDS
// configurations. Returns the exit code of what stopped it, or kExitDone.
int Prepare(const RunArgs& a, Launch& l, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla run: " << s.message() << "\n";
    return ExitCodeFor(s);
  };
  const SimSetup& s = *l.setup;
  if (Status st = FindPrograms(a, l); !st.ok()) return fail(st);
  if (Status st = PlaceOnHosts(a, l); !st.ok()) {
    // A host that cannot be reached: the swarm never ran (exit 4).
    fail(st);
    return st.code() == Status::Code::kUnavailable ? kExitSwarmFailed : ExitCodeFor(st);
  }
  // Nothing starts (nor lands on disk) that this host cannot hold.
  const int processes = l.local_processes + 2;  // + the world and the monitor
  const int robots = std::min(s.agent.modules, l.local_processes * s.swarm.robots_per_process);
  if (Status st = CheckFitsHost(ReadHostLimits(), processes, robots); !st.ok()) return fail(st);
  if (Status st = MakeRunFolder(a, l); !st.ok()) return fail(st);
  if (Status st = LeaseAndPlan(a, l); !st.ok()) {
    // No free domain, or its port taken: the swarm never ran.
    fail(st);
    return st.code() == Status::Code::kUnavailable ? kExitSwarmFailed : ExitCodeFor(st);
  }
  if (Status st = ConfigureDds(l); !st.ok()) return fail(st);
  return kExitDone;
}

void Announce(const RunArgs& a, const Launch& l, std::ostream& out) {
  const SimSetup& s = *l.setup;
  const bool monitor_remote = l.machines && (a.dashboard || a.record) && !l.machines->hosts[l.machines->monitor].local;
  out << "flotilla run: " << s.agent.modules << " robots (" << s.target.size() << "-module target, yield up to "
      << l.max_yield << ") in " << l.hosts << " agent process" << (l.hosts == 1 ? "" : "es") << " + world, domain "
      << l.domain << ", "
      << (s.swarm.virtual_time ? std::string("virtual time") : fmt::format("{}x real time", s.swarm.real_time_factor))
      << (l.machines ? fmt::format(" on {} hosts (the world on {}{})", l.machines->hosts.size(),
                                   l.machines->hosts[l.machines->world].name,
                                   monitor_remote ? ", the monitor on " + l.machines->hosts[l.machines->monitor].name : "")
                     : std::string())
      << (s.swarm.hub ? ", hub discovery" : "") << (s.agent.controller.locked ? ", locked protocol" : "") << "\n"
      << "  run folder " << l.run_dir.string() << "\n";
  out.flush();
}

// What summary.json is made of.
RunFacts FactsOf(const RunArgs& a, const Launch& l, const ProcessGroup& group, const Watched& w,
                 const RunObserver& observer, int code, double wall_s) {
  const SimSetup& s = *l.setup;
  RunFacts facts;
  facts.scenario_path = a.scenario_path;
  facts.name = l.name;
  facts.run_dir = l.run_dir;
  facts.domain = l.domain;
  facts.run_id = l.run_id;
  facts.robots = s.agent.modules;
  facts.hosts = l.hosts;
  facts.hub = s.swarm.hub;
  facts.robots_per_process = s.swarm.robots_per_process;
  facts.real_time_factor = s.swarm.real_time_factor;
  facts.virtual_time = s.swarm.virtual_time;
  facts.locked = s.agent.controller.locked;
  facts.exit_code = code;
  facts.wall_s = wall_s;
  facts.early = w.early;
  facts.pose_samples = observer.pose_samples();
  facts.pose_robots = observer.pose_robots();
  facts.dashboard_url = l.dashboard_url;
  facts.recording = l.recording;
  facts.smallest_delay_s = SmallestDelay(s.agent.link.delay);
  facts.mean_delay_s = s.agent.link.delay.Mean();
  facts.processes = ProcessEnds(l, group);
  facts.machines = HostsJson(l);
  return facts;
}

}  // namespace

StatusOr<SimSetup> LoadRunSetup(const RunArgs& a) {
  // Over several hosts, discovery goes through the world's host (O(processes)).
  SimOverrides overrides = a.overrides;
  if (!a.hosts_path.empty()) {
    if (overrides.discovery && *overrides.discovery != "hub" && *overrides.discovery != "auto") {
      return Status::InvalidArgument("--hosts runs with hub discovery, not --discovery " + *overrides.discovery);
    }
    overrides.discovery = "hub";
  }
  return LoadSimSetup(a.scenario_path, overrides);
}

int RunRun(const RunArgs& a, std::ostream& out, std::ostream& err) {
  auto setup = LoadRunSetup(a);
  if (!setup.ok()) {
    err << "flotilla run: " << setup.status().message() << "\n";
    return ExitCodeFor(setup.status());
  }
  // Said once, before anything starts (a study's runs all share them): the
  // scenario's warnings, and the factor against the delays studied from
  // the bus's typical latency (the end of a run says what it measured).
  for (const std::string& w : setup->warnings) err << "flotilla run: warning: " << w << "\n";
  if (auto w = DelayWarning(setup->swarm.real_time_factor, SmallestDelay(setup->agent.link.delay),
                            setup->swarm.real_time_factor * kTypicalBusHopP99WallS, false);
      w && !setup->swarm.virtual_time) {
    err << "flotilla run: warning: " << *w << "\n";
  }
  if (IsStudy(a, *setup)) return RunStudy(a, *setup, out, err);
  return RunOnce(a, *setup, out, err).code;
}

RunOutcome RunOnce(const RunArgs& a, const SimSetup& setup, std::ostream& out, std::ostream& err) {
  auto fail = [&](const Status& s) {
    err << "flotilla run: " << s.message() << "\n";
    return RunOutcome{ExitCodeFor(s), false};
  };
  Launch l;
  l.setup = &setup;
  if (const int code = Prepare(a, l, err); code != kExitDone) return {code, false};

  InterruptWatcher interrupt;
  auto observer = RunObserver::Open(l.domain, l.run_id, l.control_key, l.security);
  if (!observer.ok()) return fail(Status::Unavailable("cannot join DDS domain " + std::to_string(l.domain) + ": " +
                                                      observer.status().message()));
  if (a.format == "text") Announce(a, l, out);
  ProcessGroup group;
  const auto started = std::chrono::steady_clock::now();
  if (Status st = StartProcesses(a, l, group, interrupt.interrupted()); !st.ok()) {
    group.SignalAll(SIGKILL);
    if (st.code() == Status::Code::kCancelled) {
      err << "flotilla run: interrupted while starting the processes\n";
      return {kExitInterrupted, true};
    }
    return fail(st);
  }
  if (a.dashboard) {
    auto url = WaitForDashboard(l, group);
    if (!url.ok()) {
      group.SignalAll(SIGKILL);
      return fail(url.status());
    }
    l.dashboard_url = *url;
    if (a.format == "text") out << "  dashboard " << l.dashboard_url << "\n" << std::flush;
  }
  const Watched w = Watch(a, l, group, *observer, interrupt.interrupted(), out, err);
  StopAgents(l, group);
  // The run is over: what closes the dashboard kept open after it (Ctrl-C)
  // is no part of it, neither its outcome nor its wall time.
  const bool interrupted = interrupt.interrupted().load();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  StopMonitor(a, l, group, interrupt.interrupted(), out);
  const int code = OutcomeCode(l, group, w, interrupted);

  const RunFacts facts = FactsOf(a, l, group, w, *observer, code, wall_s);
  const nlohmann::json sum = Summarize(facts);
  RunOutcome outcome{code, interrupt.interrupted().load()};
  if (!l.files_lost.ok()) {
    err << "flotilla run: " << l.files_lost.message() << "; the run's folder keeps only whole files\n";
  }
  if (Status st = WriteFileAtomically((l.run_dir / "summary.json").string(), sum.dump(2) + "\n"); !st.ok()) {
    err << "flotilla run: " << st.message() << "; the run's folder keeps only whole files (exit " << kExitNotWritten
        << ")\n";
    outcome.code = kExitNotWritten;
  }
  if (a.format == "json") {
    out << sum.dump(2) << "\n";
  } else {
    Report(sum, out);
  }
  return outcome;
}

}  // namespace flotilla::deploy
