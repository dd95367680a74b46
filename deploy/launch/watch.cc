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

// The yield against the run's stop target, and the most the robots alive
// allow where that is more (the dashboard says it the same way).
std::string YieldText(const flotilla_dds_WorldStatus& st, const Launch& l) {
  const uint32_t most = st.robots_alive / static_cast<uint32_t>(l.setup->target.size());
  return std::to_string(st.yield) + "/" + std::to_string(st.max_yield) +
         (st.state != 0 && most > st.max_yield ? " (max " + std::to_string(most) + ")" : "");
}

}  // namespace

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

}  // namespace flotilla::deploy::launch
