#include "deploy/launch/host_command.h"
#include "deploy/launch/spawn_pacing.h"

#include <google/protobuf/text_format.h>
#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <stdlib.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>
#include <thread>

#include "deploy/io/atomic_file.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/host_stream.h"
#include "deploy/launch/interrupt.h"
#include "deploy/launch/process_group.h"
#include "deploy/launch/program_dir.h"
#include "deploy/launch/restart_schedule.h"
#include "deploy/io/run_plan.h"
#include "deploy/launch/version.h"

namespace flotilla::deploy {

namespace fs = std::filesystem;

CLI::App* AddHostCommand(CLI::App& app, HostArgs& a) {
  CLI::App* cmd = app.add_subcommand(
      "host", "One host's agents of a swarm run over several hosts (started by flotilla run --hosts over ssh; the "
              "launch comes on standard input)");
  cmd->add_option("--work-dir", a.work_parent, "Where this host's run folder is made (default $TMPDIR or /tmp)");
  cmd->add_flag("--keep", a.keep, "Keep this host's run folder afterwards");
  return cmd;
}

namespace {


// Writes all of `text` unless the launcher is gone; then says so once.
class Reply {
 public:
  explicit Reply(int fd) : fd_(fd) {}
  void Say(std::string_view text) {
    size_t done = 0;
    while (ok_ && done < text.size()) {
      const ssize_t w = write(fd_, text.data() + done, text.size() - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        spdlog::warn("the launcher is gone ({}): nothing more is sent", std::strerror(errno));
        ok_ = false;
        break;
      }
      done += static_cast<size_t>(w);
    }
  }
  bool ok() const { return ok_; }

 private:
  int fd_;
  bool ok_ = true;
};

// The launch, checked: this host's range of processes of a valid plan.
StatusOr<pb::HostLaunch> TakeLaunch(int in_fd) {
  auto launch = ReadLaunch(in_fd);
  if (!launch.ok()) return launch.status();
  if (launch->version() != kFlotillaVersion) {
    return Status::FailedPrecondition("the launcher is " + launch->version() + ", this host " + kFlotillaVersion +
                                      ": install the same version on every host");
  }
  auto plan = ParseRunPlan(launch->plan().SerializeAsString(), "the launch's plan");
  if (!plan.ok()) return plan.status();
  const uint64_t end = uint64_t{launch->first_process()} + launch->processes();
  // The world's or the monitor's host may run no agent; every other runs some.
  if ((launch->processes() == 0 && !launch->world() && !launch->has_monitor()) || end > static_cast<uint64_t>(plan->hosts())) {
    return Status::InvalidArgument("agent processes " + std::to_string(launch->first_process()) + ".." +
                                   std::to_string(end) + " are not the plan's (0.." + std::to_string(plan->hosts()) + ")");
  }
  for (const pb::HostFile& f : launch->file()) {
    if (!SafeRelativePath(f.path())) return Status::InvalidArgument("the launch's file \"" + f.path() + "\" is not a plain relative path");
  }
  return launch;
}

// This host's folder: the plan (its run_dir here), the DDS configuration
// and the files the launch carries.
StatusOr<fs::path> MakeFolder(const HostArgs& a, pb::HostLaunch& launch) {
  std::string parent = a.work_parent;
  if (parent.empty()) parent = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
  std::string tmpl = (fs::path(parent) / ("flotilla-" + launch.host() + "-" + std::to_string(launch.plan().run_id()) +
                                          "-XXXXXX")).string();
  if (!mkdtemp(tmpl.data())) return Status::Unavailable("cannot make a folder in " + parent + ": " + std::strerror(errno));
  const fs::path dir = tmpl;
  launch.mutable_plan()->set_run_dir(dir.string());
  std::string text;
  google::protobuf::TextFormat::PrintToString(launch.plan(), &text);
  if (Status st = WriteFileAtomically((dir / "plan.textproto").string(), text); !st.ok()) return st;
  if (Status st = WriteFileAtomically((dir / "dds-agent.xml").string(), launch.dds_config()); !st.ok()) return st;
  if (launch.world()) {
    if (Status st = WriteFileAtomically((dir / "dds-world.xml").string(), launch.world_dds_config()); !st.ok()) {
      return st;
    }
  }
  for (const pb::HostFile& f : launch.file()) {
    const fs::path path = dir / f.path();
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    fs::permissions(path.parent_path(), fs::perms::owner_all, ec);
    if (Status st = WriteFileAtomically(path.string(), f.content(), f.secret() ? FileAccess::kOwnerOnly : FileAccess::kShared);
        !st.ok()) {
      return st;
    }
  }
  return dir;
}

// Agent process `h` ("agent-H"), its log appended to (a restart's follows).
Status StartAgent(const pb::HostLaunch& launch, const fs::path& dir, int h, ProcessGroup& group, Reply& reply,
                  bool restarted = false) {
  const fs::path agent = ProgramDir() / "flotilla-agent";
  const std::string name = "agent-" + std::to_string(h);
  std::vector<std::string> argv = {agent.string(), "--plan", (dir / "plan.textproto").string(),
                                   "--host", std::to_string(h), "--log-level",
                                   launch.log_level().empty() ? "info" : launch.log_level(),
                                   "--dds-config", (dir / "dds-agent.xml").string()};
  if (restarted) argv.push_back("--restarted");
  auto r = group.Spawn(name, argv, (dir / (name + ".log")).string());
  if (!r.ok()) return r.status();
  reply.Say(StartedLine(name, group.children()[*r].pid));
  return Status::Ok();
}

// The run's world, before the agents (they wait for it), its log
// world.log; it writes world.json and history.pb into this folder.
Status StartWorld(const pb::HostLaunch& launch, const fs::path& dir, ProcessGroup& group, Reply& reply) {
  const fs::path world = ProgramDir() / "flotilla-world";
  const std::vector<std::string> argv = {world.string(), "--plan", (dir / "plan.textproto").string(), "--log-level",
                                         launch.log_level().empty() ? "info" : launch.log_level(),
                                         "--dds-config", (dir / "dds-world.xml").string()};
  auto r = group.Spawn(kWorldName, argv, (dir / "world.log").string());
  if (!r.ok()) return r.status();
  reply.Say(StartedLine(kWorldName, group.children()[*r].pid));
  return Status::Ok();
}

// The run's monitor, first of all (the recording starts with the run),
// its log monitor.log; its dashboard on this host's loopback, which the
// launcher forwards through the ssh session.
Status StartMonitor(const pb::HostLaunch& launch, const fs::path& dir, ProcessGroup& group, Reply& reply) {
  const pb::MonitorLaunch& m = launch.monitor();
  std::vector<std::string> argv = {(ProgramDir() / "flotilla-monitor").string(), dir.string(), "--log-level", "info"};
  if (m.web()) {
    argv.insert(argv.end(), {"--listen", "127.0.0.1:" + std::to_string(m.port())});
    if (m.require_token()) argv.push_back("--require-token");
  } else {
    argv.push_back("--no-web");
  }
  if (m.record()) {
    argv.insert(argv.end(), {"--record", (dir / "recording.mcap").string()});
    if (m.record_links()) argv.push_back("--record-links");
  }
  auto r = group.Spawn(kMonitorName, argv, (dir / "monitor.log").string());
  if (!r.ok()) return r.status();
  reply.Say(StartedLine(kMonitorName, group.children()[*r].pid));
  return Status::Ok();
}

Status StartAgents(const pb::HostLaunch& launch, const fs::path& dir, ProcessGroup& group, Reply& reply,
                   const std::atomic<bool>& stop) {
  // Every program this host runs is there, before any starts.
  for (const auto& [needed, program] : {std::pair{launch.has_monitor(), "flotilla-monitor"},
                                       std::pair{launch.world(), "flotilla-world"},
                                       std::pair{launch.processes() > 0, "flotilla-agent"}}) {
    const fs::path path = ProgramDir() / program;
    if (needed && access(path.c_str(), X_OK) != 0) return Status::NotFound(path.string() + " is missing on this host");
  }
  if (launch.has_monitor()) {
    if (Status st = StartMonitor(launch, dir, group, reply); !st.ok()) return st;
  }
  if (launch.world()) {
    if (Status st = StartWorld(launch, dir, group, reply); !st.ok()) return st;
  }
  for (uint32_t i = 0; i < launch.processes(); ++i) {
    if (stop.load()) return Status::Cancelled("stopped while starting the agents");
    launch::PaceSpawn(static_cast<int>(i));
    if (Status st = StartAgent(launch, dir, static_cast<int>(launch.first_process() + i), group, reply); !st.ok()) {
      return st;
    }
  }
  return Status::Ok();
}

// Every agent that ended since the last call, said once (WaitAll reaps
// too); returns those that ended early (not by the world's stop).
std::vector<std::string> SayEnded(ProcessGroup& group, Reply& reply, std::vector<bool>& said) {
  group.Reap();
  said.resize(group.children().size(), false);
  std::vector<std::string> early;
  for (size_t i = 0; i < said.size(); ++i) {
    const ProcessGroup::Child& c = group.children()[i];
    if (!c.exited || said[i]) continue;
    said[i] = true;
    reply.Say(EndedLine(c.name, c.exit_code, c.signal));
    // The world and the monitor end once, and are never started again.
    const bool agent = c.name != kWorldName && c.name != kMonitorName;
    if ((c.signal != 0 || c.exit_code != kExitDone) && agent) early.push_back(c.name);
  }
  return early;
}

// True once standard input ended (or broke): the launcher is done with us.
bool InputClosed(int in_fd, int timeout_ms) {
  pollfd p{in_fd, POLLIN, 0};
  const int r = poll(&p, 1, timeout_ms);
  if (r <= 0) return false;
  char buf[256];
  const ssize_t n = read(in_fd, buf, sizeof buf);
  return n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN);  // anything said after the launch is ignored
}

// Until the launcher is done: say what ends, and start again what the
// scenario restarts.
void Supervise(const pb::HostLaunch& launch, const fs::path& dir, int in_fd, ProcessGroup& group, Reply& reply,
               std::vector<bool>& said, const std::atomic<bool>& interrupted) {
  const double lease = launch.plan().liveliness_lease_s() > 0 ? launch.plan().liveliness_lease_s() : 1;
  RestartSchedule restarts(launch.plan().restart(), lease);
  bool url_said = !launch.has_monitor() || !launch.monitor().web();
  while (!interrupted.load() && !InputClosed(in_fd, 100)) {
    const auto now = RestartSchedule::Clock::now();
    if (!url_said) {
      std::ifstream in(dir / kDashboardUrlFile);
      std::string url;
      if (in && std::getline(in, url) && !url.empty()) {
        reply.Say(FileFrame(kDashboardUrlFile, url + "\n"));
        url_said = true;
      }
    }
    for (const std::string& name : SayEnded(group, reply, said)) {
      if (restarts.Ended(name, now)) spdlog::warn("{} ended early: started again in {:.0f} s", name, restarts.wait_s());
    }
    for (const std::string& name : restarts.Due(now)) {
      if (Status st = StartAgent(launch, dir, std::stoi(name.substr(6)), group, reply, /*restarted=*/true); !st.ok()) {
        spdlog::error("{}", st.message());
      }
    }
  }
}


void StopAgents(ProcessGroup& group, Reply& reply, std::vector<bool>& said) {
  group.SignalAll(SIGTERM);
  if (!group.WaitAll(5)) {
    spdlog::warn("agents still running 5 s after SIGTERM: killed");
    group.SignalAll(SIGKILL);
    group.WaitAll(5);
  }
  SayEnded(group, reply, said);
}

// Every log and report of the processes, back to the launcher's run
// folder, each streamed in frames. False when one is kept here instead (a
// recording beyond what a host sends: cut, it would be no recording).
bool SendFiles(const fs::path& dir, Reply& reply) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    const bool agents = n.rfind("agent-", 0) == 0 && (e.path().extension() == ".log" || e.path().extension() == ".json");
    if (e.is_regular_file() && (agents || IsWorldFile(n) || IsMonitorFile(n))) files.push_back(e.path());
  }
  bool all = true;
  std::sort(files.begin(), files.end());
  auto say = [&](std::string_view bytes) {
    reply.Say(bytes);
    return reply.ok();
  };
  for (const fs::path& f : files) {
    const bool log = f.extension() == ".log";
    const uintmax_t size = fs::file_size(f, ec);
    if (!ec && !log && size > kMaxHostFileBytes) {
      spdlog::error("{} is {} bytes, more than a host sends back ({}): it stays in {}", f.filename().string(), size,
                    kMaxHostFileBytes, dir.string());
      all = false;
      continue;
    }
    if (log && !ec && size > kMaxHostLogBytes) {
      spdlog::warn("{} is {} bytes: its first {} are sent back, the whole stays in {}", f.filename().string(), size,
                   kMaxHostLogBytes, dir.string());
      all = false;
    }
    if (Status st = SendFileFrames(f.string(), f.filename().string(), log ? kMaxHostLogBytes : kMaxHostFileBytes,
                                   kHostFilePartBytes, say);
        !st.ok()) {
      spdlog::error("{}: not sent ({})", f.filename().string(), st.message());
      // Unopened, nothing of it went; once its pieces went, the session
      // ends without "done", so the launcher keeps none of it.
      if (st.code() != Status::Code::kNotFound) return false;
      all = false;
    }
  }
  reply.Say(kDoneLine);
  return all;
}

}  // namespace

int RunHost(const HostArgs& a, int in_fd, int out_fd, std::ostream& err) {
  signal(SIGPIPE, SIG_IGN);  // a launcher gone is seen as a failed write
  InterruptWatcher interrupt;
  auto launch = TakeLaunch(in_fd);
  if (!launch.ok()) {
    err << "flotilla host: " << launch.status().message() << "\n";
    return ExitCodeFor(launch.status());
  }
  auto dir = MakeFolder(a, *launch);
  if (!dir.ok()) {
    err << "flotilla host: " << dir.status().message() << "\n";
    return ExitCodeFor(dir.status());
  }
  spdlog::info("host {}: {}{}agent processes {}..{} in {}", launch->host(), launch->has_monitor() ? "the monitor, " : "",
               launch->world() ? "the world and " : "",
               launch->first_process(), launch->first_process() + launch->processes() - 1, dir->string());
  Reply reply(out_fd);
  ProcessGroup group;
  std::vector<bool> said;  // agents whose end was said
  int code = kExitDone;
  if (Status st = StartAgents(*launch, *dir, group, reply, interrupt.interrupted()); !st.ok()) {
    err << "flotilla host: " << st.message() << "\n";
    code = st.code() == Status::Code::kCancelled ? kExitInterrupted : ExitCodeFor(st);
  } else {
    Supervise(*launch, *dir, in_fd, group, reply, said, interrupt.interrupted());
    if (interrupt.interrupted().load()) code = kExitInterrupted;
  }
  StopAgents(group, reply, said);
  const bool sent = SendFiles(*dir, reply);
  if (!a.keep && reply.ok() && sent) {
    std::error_code ec;
    fs::remove_all(*dir, ec);
  } else {
    spdlog::info("this host's files are kept in {}", dir->string());
  }
  return code;
}

}  // namespace flotilla::deploy
