// The run's world as the launcher sees it, wherever it runs: a child of
// the launcher's process group, or the world a remote host's supervisor
// started (deploy/launch/remote_host.h, HostLaunch.world). What the launcher asks
// of it is the same either way: has it ended, how, and stop it.
#pragma once

#include <vector>

#include "deploy/launch/process_group.h"
#include "deploy/launch/remote_host.h"

namespace flotilla::deploy {

class WorldProcess {
 public:
  WorldProcess() = default;
  static WorldProcess Local(int child) { return WorldProcess(child, -1); }
  static WorldProcess Remote(int remote) { return WorldProcess(-1, remote); }

  struct State {
    bool exited = false;
    int exit_code = -1;
    int signal = 0;             // killed by it (SIGHUP: its host's session was lost)
    bool session_lost = false;  // its host's session broke before the world's end was said
    int pid = 0;                // on its host; 0 until known
  };
  // As of the group's last reap and the hosts' last poll.
  State Of(const ProcessGroup& group, const std::vector<RemoteHost>& remotes) const;
  // SIGTERM stops a remote world by nothing more than the run control the
  // observer sent; SIGKILL closes its host's session, whose supervisor
  // then stops it.
  void Signal(ProcessGroup& group, const std::vector<RemoteHost>& remotes, int sig) const;

  bool remote() const { return remote_ >= 0; }
  int child() const { return child_; }    // Local: its index in the group
  int host() const { return remote_; }    // Remote: its index in the remotes

 private:
  WorldProcess(int child, int remote) : child_(child), remote_(remote) {}
  int child_ = 0, remote_ = -1;
};

}  // namespace flotilla::deploy
