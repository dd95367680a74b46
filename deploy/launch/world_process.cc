#include "deploy/launch/world_process.h"

#include <signal.h>

namespace flotilla::deploy {

WorldProcess::State WorldProcess::Of(const ProcessGroup& group, const std::vector<RemoteHost>& remotes) const {
  State s;
  if (!remote()) {
    const ProcessGroup::Child& c = group.children()[child_];
    return {c.exited, c.exit_code, c.signal, false, c.pid};
  }
  const RemoteHost& r = remotes[remote_];
  if (const RemoteHost::Agent* w = r.world()) {
    s.pid = w->pid;
    if (w->ended) return {true, w->exit_code, w->signal, false, w->pid};
  }
  // Its session gone before the host said the world ended: the launcher
  // has lost the world (what it left on that host is not coming).
  if (r.lost() || group.children()[r.ssh_index()].exited) {
    s.exited = true;
    s.signal = SIGHUP;
    s.session_lost = true;
  }
  return s;
}

void WorldProcess::Signal(ProcessGroup& group, const std::vector<RemoteHost>& remotes, int sig) const {
  if (!remote()) {
    group.Signal(child_, sig);
  } else if (sig == SIGKILL) {
    group.Signal(remotes[remote_].ssh_index(), SIGKILL);
  }
}

}  // namespace flotilla::deploy
