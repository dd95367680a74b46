// Hosts files (idl/flotilla.proto Hosts): the machines one swarm runs on,
// how the launcher reaches each, and the robots placed on them. Every bad
// value is reported at its file:line:col, before anything starts.
#pragma once

#include <string>
#include <vector>

#include "deploy/io/textproto.h"
#include "flotilla.pb.h"

namespace flotilla::deploy {

struct SshReach {
  std::string user;                  // empty: ssh's default
  std::string host;                  // what ssh connects to
  int port = 22;
  std::string identity_file;         // absolute; empty: ssh's default
  std::vector<std::string> options;  // KEY=VALUE, each given as -o
};

// A node of the Slurm allocation the launcher runs in (--hosts slurm),
// reached by a job step of one task there.
struct SrunReach {
  std::string node;  // its Slurm name; empty: not a Slurm node (ssh)
  std::string srun;  // the srun program (absolute)
};

struct HostSpec {
  std::string name;
  std::string address;          // dotted IPv4, on the swarm's network
  std::string interface;        // empty: the one with `address`
  bool local = false;           // the launcher's own machine; else `srun` when given, else `ssh`
  SshReach ssh;
  SrunReach srun;
  std::string install_dir;      // absolute; empty: the launcher's bin/
  int robots = 0;               // 0: a share of what the others leave
};

struct HostsFile {
  std::string path;
  std::vector<HostSpec> hosts;  // as written
  int world = 0;                // index of the world's host
  int monitor = 0;              // index of the recording monitor's host (default: the local one)
};

StatusOr<HostsFile> HostsFromProto(const pb::Hosts& msg, const SourceMap& where);
StatusOr<HostsFile> LoadHosts(const std::string& path);

// The agent processes one host runs, [first_process, first_process +
// processes), and their robots [first_robot, first_robot + robots): robot
// r lives in process r / robots_per_process, as on one machine.
struct Placement {
  int host = 0;
  int first_process = 0;
  int processes = 0;
  int first_robot = 0;
  int robots = 0;
};

// The swarm's agent processes over the hosts in order: each host the
// processes of its `robots`, the rest shared evenly by the hosts that ask
// for none.
StatusOr<std::vector<Placement>> PlaceRobots(const HostsFile& hosts, int modules, int robots_per_process);

}  // namespace flotilla::deploy
