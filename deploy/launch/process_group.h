// The child processes of a run: each started with its output in a log file
// and killed if the launcher dies (PR_SET_PDEATHSIG), so that no process is
// left behind; reaped without blocking; stopped by signal.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

#include "synth/status.h"

namespace flotilla::deploy {

class ProcessGroup {
 public:
  struct Child {
    std::string name;
    pid_t pid = -1;
    bool exited = false;
    int exit_code = -1;  // when exited normally
    int signal = 0;      // when killed by a signal
  };

  ProcessGroup() = default;
  ~ProcessGroup();  // kills (SIGKILL) and reaps whatever still runs
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  // The launcher's ends of a child's standard input and output.
  struct Pipes {
    int to_child = -1;    // its stdin
    int from_child = -1;  // its stdout
  };

  // Starts `argv` (argv[0] a path) with stdout and stderr appended to
  // `log_path`. Returns the child's index.
  StatusOr<int> Spawn(const std::string& name, const std::vector<std::string>& argv, const std::string& log_path);
  // The same with its stdin and stdout on pipes (close-on-exec, the caller
  // owns them) and only stderr in `log_path`: a session with the child.
  StatusOr<int> SpawnPiped(const std::string& name, const std::vector<std::string>& argv, const std::string& log_path,
                           Pipes& pipes);

  // Reaps the children that exited; returns their indices.
  std::vector<int> Reap();
  void Signal(int index, int sig);
  void SignalAll(int sig);
  // Reaps until every child exited or `timeout_s` passed; true if all did.
  bool WaitAll(double timeout_s);
  int running() const;
  const std::vector<Child>& children() const { return children_; }

 private:
  StatusOr<int> Start(const std::string& name, const std::vector<std::string>& argv, const std::string& log_path,
                      Pipes* pipes);

  std::vector<Child> children_;
};

}  // namespace flotilla::deploy
