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
#include "deploy/launch/slurm_hosts.h"
#include "deploy/launch/restart_schedule.h"
#include "deploy/launch/version.h"
#include "deploy/launch/world_process.h"
#include "deploy/launch/run_observer.h"
#include "idl/control_auth.h"
#include "deploy/io/run_plan.h"
#include "deploy/report/delay_honesty.h"
#include "deploy/launch/run_security.h"
#include "deploy/report/run_summary.h"
#include "deploy/launch/launch.h"

namespace flotilla::deploy::launch {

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
  auto machines = a.hosts_path == kSlurmHosts ? HostsOfAllocation() : LoadHosts(a.hosts_path);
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
  const int group = bus::MailboxGroup(l.hosts, l.setup->swarm.hub);
  if (Status st = WriteRunSecurity(dir.string(), {l.domain, l.run_id, l.hosts, group}); !st.ok()) return st;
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

}  // namespace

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

}  // namespace flotilla::deploy::launch
