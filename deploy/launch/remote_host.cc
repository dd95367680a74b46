#include "deploy/launch/remote_host.h"

#include <fcntl.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "deploy/io/atomic_file.h"
#include "deploy/launch/program_dir.h"
#include "deploy/launch/slurm_hosts.h"
#include "deploy/launch/version.h"

namespace flotilla::deploy {

namespace fs = std::filesystem;

std::vector<std::string> SshArgv(const HostSpec& h, const std::vector<std::string>& command) {
  std::vector<std::string> argv = {"/usr/bin/ssh", "-T", "-o", "BatchMode=yes", "-p", std::to_string(h.ssh.port)};
  bool timeout_given = false;
  for (const std::string& o : h.ssh.options) timeout_given |= o.rfind("ConnectTimeout=", 0) == 0;
  if (!timeout_given) argv.insert(argv.end(), {"-o", "ConnectTimeout=10"});
  if (!h.ssh.identity_file.empty()) argv.insert(argv.end(), {"-i", h.ssh.identity_file, "-o", "IdentitiesOnly=yes"});
  for (const std::string& o : h.ssh.options) argv.insert(argv.end(), {"-o", o});
  argv.push_back(h.ssh.user.empty() ? h.ssh.host : h.ssh.user + "@" + h.ssh.host);
  argv.push_back("--");
  argv.insert(argv.end(), command.begin(), command.end());
  return argv;
}

std::vector<std::string> ReachArgv(const HostSpec& h, const std::vector<std::string>& command) {
  return h.srun.node.empty() ? SshArgv(h, command) : SrunArgv(h.srun, command);
}

std::string RemoteFlotilla(const HostSpec& h) {
  return ((h.install_dir.empty() ? ProgramDir() : fs::path(h.install_dir)) / "flotilla").string();
}

namespace {

std::string LastLine(const std::string& text) {
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void SetNonBlocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

// One host's answer to `flotilla --version`, judged.
Status JudgeVersion(const HostSpec& h, const ProcessGroup::Child& c, const std::string& out, const std::string& err) {
  const std::string where = !h.srun.node.empty() ? "host " + h.name + " (Slurm node, by srun)"
                            : "host " + h.name + " (" + (h.ssh.user.empty() ? "" : h.ssh.user + "@") + h.ssh.host +
                                  ":" + std::to_string(h.ssh.port) + ")";
  const std::string said = LastLine(err);
  if (!c.exited) return Status::Unavailable(where + " did not answer in time");
  if (c.exit_code == 255 || c.signal != 0) {
    return Status::Unavailable(where + " cannot be reached" + (said.empty() ? "" : ": " + said));
  }
  if (c.exit_code == 127 || c.exit_code == 126) {
    return Status::FailedPrecondition(where + " has no flotilla at " + RemoteFlotilla(h) +
                                      " (set its install_dir)" + (said.empty() ? "" : ": " + said));
  }
  const std::string version = LastLine(out);
  if (c.exit_code != 0) {
    return Status::FailedPrecondition(where + ": " + RemoteFlotilla(h) + " --version failed (exit " +
                                      std::to_string(c.exit_code) + ")" + (said.empty() ? "" : ": " + said));
  }
  if (version != kFlotillaVersion) {
    return Status::FailedPrecondition(where + " has " + (version.empty() ? "no version" : version) +
                                      ", the launcher " + kFlotillaVersion + ": install the same on every host");
  }
  return Status::Ok();
}

}  // namespace

Status CheckHostsReady(const std::vector<HostSpec>& hosts, double timeout_s) {
  struct Asked {
    const HostSpec* host;
    int child;
    ProcessGroup::Pipes pipes;
    std::string out, err_path;
  };
  ProcessGroup group;
  std::vector<Asked> asked;
  auto cleanup = [&] {
    for (Asked& q : asked) {
      close(q.pipes.to_child);
      close(q.pipes.from_child);
      unlink(q.err_path.c_str());
    }
  };
  for (const HostSpec& h : hosts) {
    if (h.local) continue;
    char tmpl[] = "/tmp/flotilla-ask-XXXXXX";
    const int fd = mkstemp(tmpl);
    if (fd < 0) return Status::Unavailable(std::string("cannot make a temporary file: ") + std::strerror(errno));
    close(fd);
    Asked q{&h, -1, {}, "", tmpl};
    auto c = group.SpawnPiped("ssh-" + h.name, ReachArgv(h, {RemoteFlotilla(h), "--version"}), q.err_path, q.pipes);
    if (!c.ok()) {
      unlink(tmpl);
      cleanup();
      return c.status();
    }
    q.child = *c;
    close(q.pipes.to_child);  // it reads nothing
    q.pipes.to_child = -1;
    SetNonBlocking(q.pipes.from_child);
    asked.push_back(std::move(q));
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (group.running() > 0 && std::chrono::steady_clock::now() < deadline) {
    for (Asked& q : asked) {
      char buf[512];
      ssize_t n;
      while ((n = read(q.pipes.from_child, buf, sizeof buf)) > 0 && q.out.size() < 4096) q.out.append(buf, n);
    }
    group.Reap();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  group.SignalAll(SIGKILL);
  group.WaitAll(2);
  // Every host that fails is named, each on its own line.
  Status first = Status::Ok();
  std::string all;
  for (Asked& q : asked) {
    char buf[512];
    ssize_t n;
    while ((n = read(q.pipes.from_child, buf, sizeof buf)) > 0 && q.out.size() < 4096) q.out.append(buf, n);
    const ProcessGroup::Child& c = group.children()[q.child];
    // Killed at the deadline: it never answered.
    ProcessGroup::Child judged = c;
    if (c.signal == SIGKILL) judged.exited = false;
    if (Status st = JudgeVersion(*q.host, judged, q.out, ReadAll(q.err_path)); !st.ok()) {
      if (first.ok()) first = st;
      all += (all.empty() ? "" : "\n  ") + st.message();
    }
  }
  cleanup();
  if (first.ok()) return first;
  return first.code() == Status::Code::kUnavailable ? Status::Unavailable(all) : Status::FailedPrecondition(all);
}

namespace {

// The files a host's own processes leave: its agents', and its roles'.
std::set<std::string> FilesOf(const pb::HostLaunch& launch) {
  std::set<std::string> names;
  if (launch.world()) names.insert(kWorldFiles.begin(), kWorldFiles.end());
  if (launch.has_monitor()) names.insert(kMonitorFiles.begin(), kMonitorFiles.end());
  for (uint32_t h = launch.first_process(); h < launch.first_process() + launch.processes(); ++h) {
    const std::string agent = "agent-" + std::to_string(h);
    names.insert({agent + ".log", agent + ".json"});
  }
  return names;
}

}  // namespace

RemoteHost::RemoteHost(std::string name, int ssh, const pb::HostLaunch& launch, const fs::path& run_dir,
                       ProcessGroup::Pipes pipes)
    : name_(name),
      ssh_(ssh),
      processes_(static_cast<int>(launch.processes())),
      runs_world_(launch.world()),
      runs_monitor_(launch.has_monitor()),
      first_(static_cast<int>(launch.first_process())),
      to_(pipes.to_child),
      from_(pipes.from_child),
      reader_(name),
      files_(name, run_dir, FilesOf(launch)),
      last_heard_(std::chrono::steady_clock::now()) {}

RemoteHost::RemoteHost(RemoteHost&& o) noexcept
    : name_(std::move(o.name_)),
      ssh_(o.ssh_),
      processes_(o.processes_),
      runs_world_(o.runs_world_),
      runs_monitor_(o.runs_monitor_),
      world_(std::move(o.world_)),
      monitor_(std::move(o.monitor_)),
      dashboard_url_(std::move(o.dashboard_url_)),
      first_(o.first_),
      to_(o.to_),
      from_(o.from_),
      reader_(std::move(o.reader_)),
      agents_(std::move(o.agents_)),
      files_(std::move(o.files_)),
      last_heard_(o.last_heard_),
      done_(o.done_),
      lost_(o.lost_) {
  o.to_ = o.from_ = -1;
}

RemoteHost::~RemoteHost() {
  if (to_ >= 0) close(to_);
  if (from_ >= 0) close(from_);
}

StatusOr<RemoteHost> RemoteHost::Start(ProcessGroup& group, const HostSpec& host, const pb::HostLaunch& launch,
                                       const fs::path& run_dir, const std::string& forward) {
  ProcessGroup::Pipes pipes;
  std::vector<std::string> argv = ReachArgv(host, {RemoteFlotilla(host), "--log-level", "info", "host"});
  if (!forward.empty() && !host.srun.node.empty()) {
    return Status::InvalidArgument("host " + host.name + ": a Slurm node's dashboard cannot be forwarded (srun has no "
                                   "-L); the monitor runs on the launcher's node");
  }
  if (!forward.empty()) {
    // Before the destination: a forward that cannot be made fails the session.
    argv.insert(argv.begin() + 1, {"-L", forward, "-o", "ExitOnForwardFailure=yes"});
  }
  auto c = group.SpawnPiped("host-" + host.name, argv, (run_dir / ("host-" + host.name + ".log")).string(), pipes);
  if (!c.ok()) return c.status();
  RemoteHost r(host.name, *c, launch, run_dir, pipes);
  // The launch fits the pipe or not; either way it is written whole
  // (blocking), before the descriptor turns non-blocking for reading.
  const std::string frame = LaunchFrame(launch);
  size_t done = 0;
  while (done < frame.size()) {
    const ssize_t w = write(r.to_, frame.data() + done, frame.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return Status::Unavailable("host " + host.name + " closed its session before the launch was sent");
    done += static_cast<size_t>(w);
  }
  SetNonBlocking(r.from_);
  return r;
}

bool RemoteHost::ReadSome(int wait_ms, std::vector<HostEvent>& out) {
  if (from_ < 0 || lost_) return false;
  pollfd p{from_, POLLIN, 0};
  if (poll(&p, 1, wait_ms) <= 0) return true;
  char buf[65536];
  for (;;) {
    const ssize_t n = read(from_, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
    if (n <= 0) {
      close(from_);
      from_ = -1;
      // Its last words (done) and the end of its output can come in one
      // call, before the caller has taken the events: a host that said it
      // is done and closed has not lost its session.
      const bool said_done = std::any_of(out.begin(), out.end(), [](const HostEvent& e) {
        return e.kind == HostEvent::Kind::kDone;
      });
      if (!done_ && !said_done) lost_ = true;
      return false;
    }
    last_heard_ = std::chrono::steady_clock::now();
    auto events = reader_.Feed(buf, static_cast<size_t>(n));
    if (!events.ok()) {
      lost_ = true;
      return false;
    }
    for (HostEvent& e : *events) out.push_back(std::move(e));
  }
}

void RemoteHost::Take(HostEvent& e, std::vector<HostEvent>* ended) {
  switch (e.kind) {
    case HostEvent::Kind::kStarted:
      if (IsRole(e.name)) {
        (e.name == kWorldName ? world_ : monitor_) = {e.name, e.pid};
      } else {
        agents_.push_back({e.name, e.pid});
      }
      break;
    case HostEvent::Kind::kEnded:
      if (IsRole(e.name)) {
        Agent& role = e.name == kWorldName ? world_ : monitor_;
        if (!role.ended) {
          role.ended = true;
          role.exit_code = e.exit_code;
          role.signal = e.signal;
        }
      }
      for (auto it = agents_.rbegin(); it != agents_.rend(); ++it) {
        if (it->name != e.name || it->ended) continue;
        it->ended = true;
        it->exit_code = e.exit_code;
        it->signal = e.signal;
        break;
      }
      if (ended) ended->push_back(e);
      break;
    case HostEvent::Kind::kFile:
      if (runs_monitor_ && e.name == kDashboardUrlFile) {
        dashboard_url_ = e.content.substr(0, e.content.find('\n'));
      } else {
        files_.Take(e);
      }
      break;
    case HostEvent::Kind::kPart: files_.Take(e); break;
    case HostEvent::Kind::kDone: done_ = true; break;
  }
}

int RemoteHost::running() const {
  int n = 0;
  for (const Agent& a : agents_) n += !a.ended;
  return n;
}

std::vector<HostEvent> RemoteHost::Poll() {
  std::vector<HostEvent> got, out;
  ReadSome(0, got);
  for (HostEvent& e : got) Take(e, &out);
  return out;
}

void RemoteHost::Stop() {
  if (to_ >= 0) close(to_);
  to_ = -1;
}

StatusOr<std::vector<std::string>> RemoteHost::Collect(double idle_s) {
  const auto idle = std::chrono::duration<double>(idle_s);
  last_heard_ = std::chrono::steady_clock::now();  // silence counts from here, not from its last words mid-run
  while (!done_ && !lost_ && from_ >= 0 && std::chrono::steady_clock::now() - last_heard_ < idle) {
    std::vector<HostEvent> got;
    ReadSome(100, got);
    for (HostEvent& e : got) Take(e, nullptr);
  }
  if (!files_.error().ok()) return files_.error();
  if (!done_) {
    const std::string why =
        lost_ ? "its session broke" : "nothing from it for " + std::to_string(static_cast<int>(idle_s)) + " s";
    return Status::Unavailable("host " + name_ + " did not send all its files (" + why +
                               (files_.mid_file() ? "; one came in part and is not kept" : "") + ")");
  }
  return files_.written();
}

}  // namespace flotilla::deploy
