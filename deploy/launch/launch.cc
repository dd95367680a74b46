#include "deploy/launch/launch.h"

#include <arpa/inet.h>
#include <google/protobuf/text_format.h>
#include <netinet/in.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <thread>
#include <tuple>

#include "deploy/io/atomic_file.h"
#include "deploy/launch/dds_config.h"
#include "deploy/launch/domain_lease.h"
#include "deploy/io/exit_code.h"
#include "deploy/launch/interrupt.h"
#include "deploy/launch/process_group.h"
#include "deploy/launch/program_dir.h"
#include "deploy/launch/host_limits.h"
#include "deploy/io/hosts_io.h"
#include "deploy/launch/remote_host.h"
#include "deploy/launch/restart_schedule.h"
#include "deploy/launch/version.h"
#include "deploy/launch/world_process.h"
#include "deploy/launch/run_observer.h"
#include "idl/control_auth.h"
#include "deploy/io/run_plan.h"
#include "deploy/report/delay_honesty.h"
#include "deploy/launch/run_security.h"
#include "deploy/report/run_summary.h"
namespace flotilla::deploy::launch {

bool IsSession(const Launch& l, int child) {
  for (const RemoteHost& r : l.remotes) {
    if (r.ssh_index() == child) return true;
  }
  return false;
}

// Which process is which, for whoever wants to look (or to kill one): name,
// pid and, over several hosts, the host of a remote one.
void WriteProcessList(const Launch& l, const ProcessGroup& group) {
  std::string pids;
  for (const ProcessGroup::Child& c : group.children()) pids += c.name + " " + std::to_string(c.pid) + "\n";
  for (const RemoteHost& r : l.remotes) {
    for (const RemoteHost::Agent* role : {r.world(), r.monitor()}) {
      if (role) pids += role->name + " " + std::to_string(role->pid) + " " + r.name() + "\n";
    }
    for (const RemoteHost::Agent& e : r.agents()) pids += e.name + " " + std::to_string(e.pid) + " " + r.name() + "\n";
  }
  if (Status st = WriteFileAtomically((l.run_dir / "processes.txt").string(), pids); !st.ok()) {
    spdlog::warn("{}", st.message());
  }
}

// What a process said last in its log (its reason to end, mostly).
std::string LastLogLine(const fs::path& log_path) {
  std::ifstream log(log_path);
  std::string line, last;
  while (std::getline(log, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

}  // namespace flotilla::deploy::launch
