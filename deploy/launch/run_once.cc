#include "deploy/launch/run_once.h"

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
#include "deploy/report/run_summary.h"
#include "deploy/launch/launch.h"

namespace flotilla::deploy::launch {
namespace {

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
  facts.late_hop_s = s.swarm.late_hop_s;
  facts.processes = ProcessEnds(l, group);
  facts.machines = HostsJson(l);
  return facts;
}

}  // namespace
}  // namespace flotilla::deploy::launch

namespace flotilla::deploy {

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

RunOutcome RunOnce(const RunArgs& a, const SimSetup& setup, std::ostream& out, std::ostream& err) {
  using namespace launch;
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
