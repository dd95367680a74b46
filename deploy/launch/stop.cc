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

}  // namespace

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

}  // namespace flotilla::deploy::launch
