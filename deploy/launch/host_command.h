// `flotilla host`: one host's share of a swarm run over several hosts,
// started by `flotilla run --hosts` over ssh (deploy/launch/host_stream.h is the
// session). It reads everything it needs from its standard input (no file
// system is shared), runs the host's agent processes in a folder of its
// own, says on its standard output when each ends, and stops them when its
// standard input closes (the launcher is done, or its ssh session ended:
// a remote command gets no SIGHUP without a terminal). Then it sends back
// every process's log and report, and removes its folder.
#pragma once

#include <CLI/CLI.hpp>

#include <ostream>
#include <string>

namespace flotilla::deploy {

struct HostArgs {
  std::string work_parent;  // where its folder is made; default $TMPDIR or /tmp
  bool keep = false;        // keep the folder afterwards
};

CLI::App* AddHostCommand(CLI::App& app, HostArgs& args);
// The session on `in_fd` and `out_fd`; what goes wrong is said on `err`
// (the ssh session's stderr: the launcher's host-NAME.log).
int RunHost(const HostArgs& args, int in_fd, int out_fd, std::ostream& err);

}  // namespace flotilla::deploy
