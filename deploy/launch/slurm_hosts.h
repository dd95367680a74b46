// `flotilla run --hosts slurm`: one swarm over the nodes of the Slurm
// allocation the command runs in (an sbatch script, or a shell that srun
// started inside salloc), as a hosts file would place it. The node the
// command runs on is the local host (the world's and the monitor's); every
// other node is a host reached by srun, a job step of one task on that
// node whose standard input and output are the session with its
// `flotilla host` (deploy/launch/host_stream.h), as ssh's are. Each node's
// address is the one Slurm has for it (its NodeAddr).
#pragma once

#include "deploy/io/hosts_io.h"

namespace flotilla::deploy {

inline constexpr const char* kSlurmHosts = "slurm";  // --hosts slurm

// The allocation's nodes as hosts; an error says why there are none (not
// in an allocation, not on one of its nodes, Slurm's commands missing).
StatusOr<HostsFile> HostsOfAllocation();

// srun's command line that runs `command` on `node` as one task of its own
// step: sharing the allocation's processors with the other steps, its
// output unbuffered (a byte stream, not lines), quiet.
std::vector<std::string> SrunArgv(const SrunReach& reach, const std::vector<std::string>& command);

}  // namespace flotilla::deploy
