#include "deploy/launch/slurm_hosts.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "deploy/launch/capture.h"

namespace flotilla::deploy {
namespace {

namespace fs = std::filesystem;

std::string Env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

// A program as a shell finds it on PATH; empty when none.
std::string OnPath(const std::string& program) {
  std::istringstream dirs(Env("PATH"));
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const fs::path p = fs::path(dir.empty() ? "." : dir) / program;
    if (access(p.c_str(), X_OK) == 0) return fs::absolute(p).string();
  }
  return "";
}

StatusOr<std::vector<std::string>> NodesOf(const std::string& list) {
  auto r = Capture({"scontrol", "show", "hostnames", list});
  if (!r.ok()) return Status::Unavailable("--hosts slurm: scontrol: " + r.status().message());
  if (r->code != 0) return Status::Unavailable("--hosts slurm: scontrol show hostnames " + list + ": " + r->err);
  std::vector<std::string> nodes;
  std::istringstream in(r->out);
  for (std::string n; in >> n;) nodes.push_back(n);
  if (nodes.empty()) return Status::Unavailable("--hosts slurm: the allocation's node list " + list + " names no node");
  return nodes;
}

// Dotted IPv4 of a name or address.
StatusOr<std::string> Ipv4Of(const std::string& name) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(name.c_str(), nullptr, &hints, &found); rc != 0 || !found) {
    return Status::Unavailable("--hosts slurm: cannot resolve " + name + ": " + gai_strerror(rc));
  }
  char text[INET_ADDRSTRLEN] = "";
  inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(found->ai_addr)->sin_addr, text, sizeof text);
  freeaddrinfo(found);
  return std::string(text);
}

// The node's address as Slurm has it (NodeAddr, which defaults to its name).
StatusOr<std::string> AddressOf(const std::string& node) {
  auto r = Capture({"scontrol", "show", "node", node, "--oneliner"});
  if (!r.ok()) return Status::Unavailable("--hosts slurm: scontrol: " + r.status().message());
  if (r->code != 0) return Status::Unavailable("--hosts slurm: scontrol show node " + node + ": " + r->err);
  std::istringstream in(r->out);
  for (std::string field; in >> field;) {
    if (field.rfind("NodeAddr=", 0) == 0) return Ipv4Of(field.substr(9));
  }
  return Ipv4Of(node);
}

}  // namespace

StatusOr<HostsFile> HostsOfAllocation() {
  const std::string job = Env("SLURM_JOB_ID"), here = Env("SLURMD_NODENAME");
  std::string list = Env("SLURM_JOB_NODELIST");
  if (list.empty()) list = Env("SLURM_NODELIST");
  if (job.empty() || list.empty()) {
    return Status::FailedPrecondition(
        "--hosts slurm: not inside a Slurm allocation (no SLURM_JOB_ID and SLURM_JOB_NODELIST): run it in an sbatch "
        "script, or in a shell srun starts inside salloc");
  }
  const std::string srun = OnPath("srun");
  if (srun.empty()) return Status::FailedPrecondition("--hosts slurm: no srun on PATH");
  auto nodes = NodesOf(list);
  if (!nodes.ok()) return nodes.status();
  HostsFile f;
  f.path = "--hosts slurm (job " + job + ", nodes " + list + ")";
  for (const std::string& node : *nodes) {
    HostSpec h;
    h.name = node;
    auto address = AddressOf(node);
    if (!address.ok()) return address.status();
    h.address = *address;
    h.local = node == here;
    if (h.local) {
      f.world = f.monitor = static_cast<int>(f.hosts.size());
    } else {
      h.srun = {node, srun};
    }
    f.hosts.push_back(std::move(h));
  }
  if (std::none_of(f.hosts.begin(), f.hosts.end(), [](const HostSpec& h) { return h.local; })) {
    return Status::FailedPrecondition("--hosts slurm: this shell is not on a node of job " + job + " (" + list +
                                      "); salloc's shell runs where salloc was typed: start the run with srun "
                                      "--pty, or in an sbatch script");
  }
  return f;
}

std::vector<std::string> SrunArgv(const SrunReach& reach, const std::vector<std::string>& command) {
  std::vector<std::string> argv = {reach.srun,  "--nodes=1", "--ntasks=1", "--nodelist=" + reach.node,
                                   "--overlap", "--unbuffered", "--quiet", "--job-name=flotilla-host"};
  argv.insert(argv.end(), command.begin(), command.end());
  return argv;
}

}  // namespace flotilla::deploy
