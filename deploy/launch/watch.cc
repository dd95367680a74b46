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

#include "agent/intervention.h"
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
#include "deploy/launch/run_pace.h"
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

namespace {

using Clock = std::chrono::steady_clock;

std::string EndText(int signal, int exit_code) {
  return signal ? std::string("signal ") + strsignal(signal) : "exit " + std::to_string(exit_code);
}

// One run watched until its world ends, a step at a time: what ended on
// this host and on the others, the restarts due, a process lost before the
// start, the progress, and the stop (Ctrl-C, the wall limit).
class Watcher {
 public:
  Watcher(const RunArgs& a, Launch& l, ProcessGroup& group, RunObserver& observer, const std::atomic<bool>& interrupted,
          std::ostream& out, std::ostream& err)
      : a_(a), l_(l), group_(group), observer_(observer), interrupted_(interrupted), out_(out), err_(err),
        tty_(isatty(STDOUT_FILENO) != 0 && a.format == "text"),
        pace_(PaceLimits{l.setup->swarm.time_limit_s, a.wall_limit_s}) {}

  Watched Run() {
    for (;;) {
      TakeLocalEnds();
      bool started_more = StartRestartsDue();
      started_more |= PollRemotes();
      if (started_more) WriteProcessList(l_, group_);
      FailAnEarlyStart();
      if (WorldEnded()) break;
      Progress(observer_.Poll());
      StopWhenAsked();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (tty_) out_ << "\n";
    w_.clock_ran = clock_ran_;
    SayHowTheWorldEnded();
    return w_;
  }

 private:
  double Wall() const { return std::chrono::duration<double>(Clock::now() - started_).count(); }
  bool WorldEnded() const { return l_.world.Of(group_, l_.remotes).exited; }

  // An agent the run's schedule kills dies by SIGKILL, by its own hand, at
  // the kill's time: as planned, not early.
  bool KilledBySchedule(const std::string& name, int signal) const {
    if (signal != SIGKILL || name.rfind("agent-", 0) != 0) return false;
    const int modules = static_cast<int>(l_.plan.modules());
    const int per = static_cast<int>(std::max<uint32_t>(1, l_.plan.robots_per_process()));
    const int h = std::atoi(name.c_str() + 6);
    for (const pb::Intervention& x : l_.plan.intervention()) {
      if (!x.kill()) continue;
      auto robots = agent::RobotSet::Parse(x.robots(), modules);
      for (int r = h * per; robots.ok() && r < std::min(modules, (h + 1) * per); ++r) {
        if (robots->Has(static_cast<uint32_t>(r))) return true;
      }
    }
    return false;
  }

  void Early(const std::string& name) {
    w_.early.push_back(name);
    if (!clock_ran_ && !first_early_) first_early_ = {name, Clock::now()};
  }

  void Stop() {
    observer_.Stop();
    l_.world.Signal(group_, l_.remotes, SIGTERM);
    stop_sent_ = true;
    stop_at_ = Clock::now();
  }

  // This host's children that ended: the dashboard (the run goes on), a
  // remote host's session (its agents gone with it), an agent early.
  void TakeLocalEnds() {
    for (int i : group_.Reap()) {
      const ProcessGroup::Child& c = group_.children()[i];
      if (i == l_.monitor) {
        spdlog::warn("the dashboard ended ({}); the run goes on", EndText(c.signal, c.exit_code));
        continue;
      }
      if (IsSession(l_, i)) {
        if (WorldEnded()) continue;
        spdlog::warn("the ssh session of {} ended mid-run ({}); see {}", c.name, EndText(c.signal, c.exit_code),
                     (l_.run_dir / (c.name + ".log")).string());
        Early(c.name);
        continue;
      }
      // An agent ends by itself only when the world's clock stops (exit 0).
      const bool world = !l_.world.remote() && i == l_.world.child();
      if (world || WorldEnded() || (c.signal == 0 && c.exit_code == kExitDone)) continue;
      const bool planned = KilledBySchedule(c.name, c.signal);
      if (planned) {
        spdlog::info("{} killed, as the run's schedule says", c.name);
      } else {
        spdlog::warn("{} ended early ({})", c.name, EndText(c.signal, c.exit_code));
      }
      // (Scheduled even before the observer has seen the clock run: a death
      // before the start fails the run first, a second after it.)
      if (l_.restarts.Ended(c.name, Clock::now())) {
        spdlog::warn("{} starts again in {:.0f} s, its robots fresh", c.name, l_.restarts.wait_s());
      }
      if (!planned) Early(c.name);
    }
  }

  // --restart fresh: the agents whose time to start again has come.
  bool StartRestartsDue() {
    bool started = false;
    for (const std::string& name : l_.restarts.Due(Clock::now())) {
      if (WorldEnded()) break;
      std::vector<std::string> argv = l_.agent_argv.at(name);
      argv.push_back("--restarted");
      auto r = group_.Spawn(name, argv, (l_.run_dir / (name + ".log")).string());
      if (!r.ok()) spdlog::error("{} cannot start again: {}", name, r.status().message());
      started = true;
    }
    return started;
  }

  // What every remote host said: its processes' starts and ends.
  bool PollRemotes() {
    bool started = false;
    for (RemoteHost& r : l_.remotes) {
      const size_t before = r.agents().size();
      const bool world_known = r.world() != nullptr;
      for (const HostEvent& e : r.Poll()) {
        if (r.IsRole(e.name)) continue;  // the world's end is the loop's; the monitor's is not a robot's
        if (WorldEnded() || (e.signal == 0 && e.exit_code == kExitDone)) continue;
        if (KilledBySchedule(e.name, e.signal)) {
          spdlog::info("{} on host {} killed, as the run's schedule says", e.name, r.name());
          continue;
        }
        spdlog::warn("{} on host {} ended early ({})", e.name, r.name(), EndText(e.signal, e.exit_code));
        Early(e.name);
      }
      started |= r.agents().size() != before || (r.world() != nullptr) != world_known;
      if (r.monitor() && r.monitor()->ended && !monitor_said_) {
        monitor_said_ = true;
        spdlog::warn("the monitor on host {} ended (exit {}); the run goes on", r.name(), r.monitor()->exit_code);
      }
    }
    return started;
  }

  // A process lost before the clock ran: the world would wait for it
  // until the discovery timeout, so the swarm cannot start; say so now.
  // (The world's status comes at 5 Hz: a death just after the start is
  // given a second to show that the clock did run.)
  void FailAnEarlyStart() {
    if (!first_early_ || clock_ran_ || stop_sent_ || Clock::now() - first_early_->second <= std::chrono::seconds(1)) {
      return;
    }
    err_ << "flotilla run: " << first_early_->first << " failed before the run started; see "
         << (l_.run_dir / (first_early_->first + ".log")).string() << "\n";
    w_.startup_failed = true;
    Stop();
  }

  // A line on a terminal, redrawn; in a log, one when the yield, its target
  // or the living robots change, and every few seconds between, so that a
  // run slow to finish shows how it goes: its pace (simulated seconds and
  // encounters per wall second) and when it should end. A stopped world's
  // status is the report's to tell (a world that refused to start stops
  // without running).
  void Progress(const std::optional<flotilla_dds_WorldStatus>& st) {
    constexpr double kLineEveryS = 10;
    if (st && st->state >= bus::kRunning) clock_ran_ = true;
    if (st) WarnIfLate(*st);  // the last status too: a short run
    if (!st || st->state == bus::kStopped) return;
    const double sim_s = static_cast<double>(st->sim_time_ns) * 1e-9;
    if (st->state == bus::kRunning) pace_.Note(Wall(), sim_s, st->encounters, st->yield, st->max_yield);
    if (st->state == bus::kPaused) pace_.Forget();
    const std::string t = Secs(sim_s);
    const std::string pace = st->state == bus::kRunning ? pace_.Text() : "";
    if (tty_) {
      out_ << "\r  t " << t << "  yield " << YieldText(*st, l_) << "  robots "
           << (st->state == 0 ? st->robots_discovered : st->robots_alive) << "/" << st->robots_expected
           << (st->state == 0 ? " discovered" : " alive") << "  links " << st->links << "  wall "
           << static_cast<int>(Wall()) << " s" << (st->state == bus::kPaused ? "  (paused)" : pace) << "   "
           << std::flush;
      return;
    }
    const auto line = std::make_tuple(st->yield, st->max_yield, st->robots_alive);
    if (a_.format != "text" || st->state == bus::kWaiting ||
        (line == last_line_ && Wall() - last_line_wall_ < kLineEveryS)) {
      return;
    }
    last_line_ = line;
    last_line_wall_ = Wall();
    out_ << "  t " << t << "  yield " << YieldText(*st, l_) << "  robots alive " << st->robots_alive << "/"
         << st->robots_expected << "  links " << st->links << (st->state == bus::kPaused ? "  (paused)" : pace)
         << "\n"
         << std::flush;
  }

  // A machine that falls behind delivers link messages late (wall) whatever
  // the factor: said once, while the run goes on, so that the user does not
  // wait for a result about the machine (the report says it again).
  void WarnIfLate(const flotilla_dds_WorldStatus& st) {
    // The first hops of a run come as the last processes are discovered,
    // and a few of them late say nothing of the run: a share over the
    // run's bound is said once a thousand hops are in, a share ten times
    // over it once a hundred are.
    constexpr uint64_t kFewHops = 100, kEnoughHops = 1000;
    if (late_warned_ || l_.setup->swarm.virtual_time || st.hops < kFewHops) return;
    const double share = static_cast<double>(st.late_hops) / static_cast<double>(st.hops);
    const double bound = st.hops >= kEnoughHops ? run_defaults::kLateShare : 10 * run_defaults::kLateShare;
    if (share <= bound) return;
    late_warned_ = true;
    err_ << (tty_ ? "\n" : "") << "flotilla run: " << LateHopsText(share, l_.setup->swarm.late_hop_s) << " so far ("
         << st.late_hops << " of " << st.hops
         << "): the machine falls behind the swarm; fewer processes, or a lower --rtf, keep them honest\n";
  }

  // Ctrl-C or the wall limit stops the world; one that does not stop within
  // 10 s is killed.
  void StopWhenAsked() {
    const bool over_time = a_.wall_limit_s > 0 && Wall() > a_.wall_limit_s;
    if ((interrupted_.load() || over_time) && !stop_sent_) {
      w_.wall_limited = over_time && !interrupted_.load();
      if (w_.wall_limited) err_ << "flotilla run: the wall-clock limit (" << a_.wall_limit_s << " s) passed: stopping\n";
      Stop();
    }
    if (stop_at_ && Clock::now() - *stop_at_ > std::chrono::seconds(10)) {
      l_.world.Signal(group_, l_.remotes, SIGKILL);  // a world that does not stop
    }
  }

  void SayHowTheWorldEnded() {
    const WorldProcess::State world = l_.world.Of(group_, l_.remotes);
    if (world.session_lost) {
      const RemoteHost& r = l_.remotes[l_.world.host()];
      const fs::path log = l_.run_dir / ("host-" + r.name() + ".log");
      const std::string said = LastLogLine(log);
      err_ << "flotilla run: the session with the world's host " << r.name() << " was lost"
           << (clock_ran_ ? " mid-run" : "") << (said.empty() ? "" : " (" + said + ")") << "; see " << log.string()
           << "\n";
    } else if (world.signal && clock_ran_) {
      err_ << "flotilla run: the world died mid-run (" << strsignal(world.signal) << "); see "
           << (l_.run_dir / "world.log").string() << (l_.world.remote() ? " (sent back by its host)" : "") << "\n";
    }
  }

  const RunArgs& a_;
  Launch& l_;
  ProcessGroup& group_;
  RunObserver& observer_;
  const std::atomic<bool>& interrupted_;
  std::ostream& out_;
  std::ostream& err_;
  const bool tty_;
  const Clock::time_point started_ = Clock::now();
  Watched w_;
  bool stop_sent_ = false, clock_ran_ = false, monitor_said_ = false, late_warned_ = false;
  std::optional<std::pair<std::string, Clock::time_point>> first_early_;
  std::optional<Clock::time_point> stop_at_;
  std::tuple<uint32_t, uint32_t, uint32_t> last_line_{UINT32_MAX, 0, 0};
  double last_line_wall_ = 0;
  RunPace pace_;
};

}  // namespace

// Progress, interrupts, the world's end and early deaths, until the world ends.
Watched Watch(const RunArgs& a, Launch& l, ProcessGroup& group, RunObserver& observer,
              const std::atomic<bool>& interrupted, std::ostream& out, std::ostream& err) {
  return Watcher(a, l, group, observer, interrupted, out, err).Run();
}

}  // namespace flotilla::deploy::launch
