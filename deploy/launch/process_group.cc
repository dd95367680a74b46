#include "deploy/launch/process_group.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

namespace flotilla::deploy {

ProcessGroup::~ProcessGroup() {
  SignalAll(SIGKILL);
  WaitAll(5);
}

StatusOr<int> ProcessGroup::Spawn(const std::string& name, const std::vector<std::string>& argv,
                                  const std::string& log_path) {
  return Start(name, argv, log_path, nullptr);
}

StatusOr<int> ProcessGroup::SpawnPiped(const std::string& name, const std::vector<std::string>& argv,
                                       const std::string& log_path, Pipes& pipes) {
  return Start(name, argv, log_path, &pipes);
}

StatusOr<int> ProcessGroup::Start(const std::string& name, const std::vector<std::string>& argv,
                                  const std::string& log_path, Pipes* pipes) {
  if (argv.empty()) return Status::InvalidArgument("nothing to start");
  // Everything the child needs is prepared before fork: after it, only
  // async-signal-safe calls until exec.
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int log = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log < 0) return Status::Unavailable("cannot open " + log_path + ": " + std::strerror(errno));
  int in[2] = {-1, -1}, out[2] = {-1, -1};
  auto close_all = [&] {
    for (int fd : {log, in[0], in[1], out[0], out[1]}) {
      if (fd >= 0) close(fd);
    }
  };
  if (pipes && (pipe2(in, O_CLOEXEC) != 0 || pipe2(out, O_CLOEXEC) != 0)) {
    const int e = errno;
    close_all();
    return Status::Unavailable("cannot make pipes for " + name + ": " + std::strerror(e));
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    const int e = errno;
    close_all();
    return Status::Unavailable("cannot start " + name + ": " + std::strerror(e));
  }
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // the launcher died before prctl
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);  // the launcher blocks SIGINT/SIGTERM for its watcher
    setpgid(0, 0);  // a terminal's Ctrl-C goes to the launcher, which stops the run in order
    if (pipes) {
      dup2(in[0], STDIN_FILENO);
      dup2(out[1], STDOUT_FILENO);
    } else {
      // Nothing of the launcher's input (a terminal, or a host's ssh session) reaches it.
      const int null = open("/dev/null", O_RDONLY);
      if (null >= 0) dup2(null, STDIN_FILENO);
      dup2(log, STDOUT_FILENO);
    }
    dup2(log, STDERR_FILENO);
    // Nothing else of the launcher's (its DDS sockets above all) crosses exec.
    close_range(3, ~0U, 0);
    execv(args[0], args.data());
    const char msg[] = "exec failed\n";
    (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
    _exit(127);
  }
  close(log);
  if (pipes) {
    close(in[0]);
    close(out[1]);
    pipes->to_child = in[1];
    pipes->from_child = out[0];
  }
  children_.push_back({name, pid});
  return static_cast<int>(children_.size()) - 1;
}

std::vector<int> ProcessGroup::Reap() {
  std::vector<int> out;
  for (size_t i = 0; i < children_.size(); ++i) {
    Child& c = children_[i];
    if (c.exited) continue;
    int status = 0;
    const pid_t r = waitpid(c.pid, &status, WNOHANG);
    if (r != c.pid) continue;
    c.exited = true;
    if (WIFEXITED(status)) c.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) c.signal = WTERMSIG(status);
    out.push_back(static_cast<int>(i));
  }
  return out;
}

void ProcessGroup::Signal(int index, int sig) {
  const Child& c = children_[index];
  if (!c.exited) kill(c.pid, sig);
}

void ProcessGroup::SignalAll(int sig) {
  for (size_t i = 0; i < children_.size(); ++i) Signal(static_cast<int>(i), sig);
}

bool ProcessGroup::WaitAll(double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    Reap();
    if (running() == 0) return true;
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

int ProcessGroup::running() const {
  int n = 0;
  for (const Child& c : children_) n += !c.exited;
  return n;
}

}  // namespace flotilla::deploy
