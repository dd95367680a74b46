#include "deploy/launch/host_limits.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace flotilla::deploy {

namespace {

// The first number in a file; -1 if none (or "max").
int64_t ReadNumber(const std::string& path) {
  std::ifstream in(path);
  int64_t v = -1;
  if (!(in >> v)) return -1;
  return v;
}

// This process's cgroup path under a v1 controller, or the v2 path ("").
std::string CgroupPath(const std::string& controller) {
  std::ifstream in("/proc/self/cgroup");
  std::string line, v2;
  while (std::getline(in, line)) {
    const size_t a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string names = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
    if (names.empty()) v2 = path;
    std::stringstream ss(names);
    std::string name;
    while (std::getline(ss, name, ',')) {
      if (name == controller) return "/sys/fs/cgroup/" + controller + path;
    }
  }
  return "/sys/fs/cgroup" + v2;
}

void Lower(int64_t v, const std::string& what, int64_t& best, std::string& name) {
  if (v < 0) return;
  if (best < 0 || v < best) {
    best = v;
    name = what;
  }
}

int64_t TasksNow() {
  // /proc/loadavg: "0.00 0.01 0.05 2/345 6789": 345 tasks exist.
  std::ifstream in("/proc/loadavg");
  std::string a, b, c, tasks;
  if (!(in >> a >> b >> c >> tasks)) return 0;
  const size_t slash = tasks.find('/');
  return slash == std::string::npos ? 0 : std::stoll(tasks.substr(slash + 1));
}

}  // namespace

HostLimits ReadHostLimits() {
  HostLimits h;
  const int64_t now = TasksNow();
  auto free_of = [&](int64_t max) { return max < 0 ? -1 : std::max<int64_t>(0, max - now); };
  Lower(free_of(ReadNumber("/proc/sys/kernel/pid_max")), "kernel.pid_max", h.tasks_free, h.tasks_limit);
  Lower(free_of(ReadNumber("/proc/sys/kernel/threads-max")), "kernel.threads-max", h.tasks_free, h.tasks_limit);
  rlimit r{};
  // Root is not held to RLIMIT_NPROC.
  if (geteuid() != 0 && getrlimit(RLIMIT_NPROC, &r) == 0 && r.rlim_cur != RLIM_INFINITY) {
    Lower(free_of(static_cast<int64_t>(r.rlim_cur)), "the user's process limit (ulimit -u)", h.tasks_free,
          h.tasks_limit);
  }
  const std::string pids = CgroupPath("pids");
  const int64_t pids_max = ReadNumber(pids + "/pids.max"), pids_now = ReadNumber(pids + "/pids.current");
  if (pids_max >= 0 && pids_now >= 0) {
    Lower(std::max<int64_t>(0, pids_max - pids_now), "the cgroup's pids.max", h.tasks_free, h.tasks_limit);
  }

  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  int64_t kb = 0;
  std::string unit;
  while (meminfo >> key >> kb >> unit) {
    if (key == "MemAvailable:") Lower(kb * 1024, "MemAvailable", h.memory_free_bytes, h.memory_limit);
  }
  const std::string mem = CgroupPath("memory");
  for (const auto& [limit, usage] : {std::pair{"/memory.max", "/memory.current"},
                                     std::pair{"/memory.limit_in_bytes", "/memory.usage_in_bytes"}}) {
    const int64_t max = ReadNumber(mem + limit), used = ReadNumber(mem + usage);
    // v1 reports "no limit" as a number near 2^63.
    if (max >= 0 && used >= 0 && max < (int64_t{1} << 60)) {
      Lower(std::max<int64_t>(0, max - used), "the cgroup's memory limit", h.memory_free_bytes, h.memory_limit);
    }
  }
  return h;
}

Status CheckFitsHost(const HostLimits& h, int processes, int robots) {
  const int64_t tasks = static_cast<int64_t>(processes) * kThreadsPerProcess;
  const int64_t bytes = static_cast<int64_t>(processes) * kBytesPerProcess + static_cast<int64_t>(robots) * kBytesPerRobot;
  auto gib = [](int64_t b) {
    std::ostringstream o;
    o.precision(3);
    o << static_cast<double>(b) / static_cast<double>(1ll << 30) << " GiB";
    return o.str();
  };
  const std::string cure = ": pack robots into fewer processes (--robots-per-process K)";
  if (h.tasks_free >= 0 && tasks > h.tasks_free) {
    return Status::InvalidArgument(std::to_string(processes) + " processes need about " + std::to_string(tasks) +
                                   " threads; this host has room for " + std::to_string(h.tasks_free) + " (" +
                                   h.tasks_limit + ")" + cure);
  }
  if (h.memory_free_bytes >= 0 && bytes > h.memory_free_bytes) {
    return Status::InvalidArgument(std::to_string(processes) + " processes of " + std::to_string(robots) +
                                   " robots need about " + gib(bytes) + " of memory; " + gib(h.memory_free_bytes) +
                                   " is free (" + h.memory_limit + ")" + cure);
  }
  return Status::Ok();
}

}  // namespace flotilla::deploy
