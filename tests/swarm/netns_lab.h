// A lab of "hosts" for the multi-host tests: network namespaces of the
// test's own, joined by veth pairs on a bridge, with addresses that exist
// only inside them, and an sshd in each (generated host and user keys, no
// passwords). Everything it made is removed when it goes, and what an
// earlier test process left (it was killed) is removed when the next starts.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "tests/swarm/swarm_harness.h"

namespace flotilla::swarm_testing {

class NetnsLab {
 public:
  // Why no lab can be made here (not root, no iproute2 or OpenSSH), or nothing.
  static std::optional<std::string> Unavailable() {
    if (geteuid() != 0) return "network namespaces need root";
    for (const char* p : {"/usr/sbin/ip", "/usr/sbin/sshd", "/usr/bin/ssh", "/usr/bin/ssh-keygen"}) {
      if (access(p, X_OK) != 0) return std::string(p) + " is missing (deploy/setup.sh installs it)";
    }
    return std::nullopt;
  }

  explicit NetnsLab(int hosts) : prefix_("ft" + std::to_string(getpid() % 100000)), hosts_(hosts) {
    RemoveStale();
    dir_ = fs::temp_directory_path() / ("flotilla-lab-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    octet_ = std::to_string(getpid() % 250 + 1);
    made_ = Make();
  }

  ~NetnsLab() { Remove(); }
  NetnsLab(const NetnsLab&) = delete;
  NetnsLab& operator=(const NetnsLab&) = delete;

  bool ok() const { return made_; }
  const std::string& error() const { return error_; }
  const fs::path& dir() const { return dir_; }

  int hosts() const { return hosts_; }
  std::string ns(int i) const { return prefix_ + static_cast<char>('a' + i); }
  std::string address(int i) const { return "10.213." + octet_ + "." + std::to_string(i + 1); }
  // An address on the lab's network that no host has.
  std::string nobody() const { return "10.213." + octet_ + ".200"; }
  // `cmd` run in host i's namespace.
  std::string In(int i, const std::string& cmd) const { return "/usr/sbin/ip netns exec " + ns(i) + " " + cmd; }

  // Host i's link to the bridge, down (a cut cable) and up again.
  bool Cut(int i) { return Shell("/usr/sbin/ip link set " + BridgePort(i) + " down").code == 0; }
  bool Heal(int i) { return Shell("/usr/sbin/ip link set " + BridgePort(i) + " up").code == 0; }

  // A hosts file: host 0 ("a") local, the launcher's, the others over ssh
  // with the lab's key, flotilla from `install_dir`; the world on
  // `world_host` and the monitor on `monitor_host` ("a" when empty).
  fs::path WriteHosts(const std::string& name, const std::string& install_dir, const std::string& world_host = "",
                      const std::string& monitor_host = "") const {
    std::ostringstream t;
    for (int i = 0; i < hosts_; ++i) {
      t << "host {\n  name: \"" << static_cast<char>('a' + i) << "\"\n  address: \"" << address(i) << "\"\n";
      if (i == 0) {
        t << "  local {}\n";
      } else {
        t << "  ssh { user: \"root\" port: 2222 identity_file: \"" << (dir_ / "user_key").string() << "\"\n"
          << "        option: \"StrictHostKeyChecking=no\" option: \"UserKnownHostsFile=/dev/null\""
          << " option: \"LogLevel=ERROR\" option: \"ConnectTimeout=3\" }\n  install_dir: \"" << install_dir << "\"\n";
      }
      t << "}\n";
    }
    if (!world_host.empty()) t << "world_host: \"" << world_host << "\"\n";
    if (!monitor_host.empty()) t << "monitor_host: \"" << monitor_host << "\"\n";
    const fs::path p = dir_ / name;
    std::ofstream(p) << t.str();
    return p;
  }

  // The processes in host i's namespace other than its sshd.
  std::vector<pid_t> Processes(int i) const {
    std::vector<pid_t> out;
    std::istringstream in(Shell("/usr/sbin/ip netns pids " + ns(i)).output);
    const pid_t sshd = SshdPid(i);
    for (pid_t p; in >> p;) {
      if (p != sshd) out.push_back(p);
    }
    return out;
  }

 private:
  std::string BridgePort(int i) const { return prefix_ + "v" + std::to_string(i); }
  std::string Bridge() const { return prefix_ + "br"; }

  bool Step(const std::string& cmd) {
    const Outcome o = Shell(cmd);
    if (o.code != 0) error_ = cmd + ": " + o.output;
    return o.code == 0;
  }

  bool Make() {
    if (!Step("/usr/sbin/ip link add " + Bridge() + " type bridge") || !Step("/usr/sbin/ip link set " + Bridge() + " up")) {
      return false;
    }
    const fs::path host_key = dir_ / "host_key", user_key = dir_ / "user_key";
    if (!Step("/usr/bin/ssh-keygen -q -t ed25519 -N '' -f " + host_key.string()) ||
        !Step("/usr/bin/ssh-keygen -q -t ed25519 -N '' -f " + user_key.string())) {
      return false;
    }
    fs::create_directories("/run/sshd");
    for (int i = 0; i < hosts_; ++i) {
      const std::string peer = prefix_ + "p" + std::to_string(i);
      if (!Step("/usr/sbin/ip netns add " + ns(i)) ||
          !Step("/usr/sbin/ip link add " + BridgePort(i) + " type veth peer name " + peer) ||
          !Step("/usr/sbin/ip link set " + peer + " netns " + ns(i)) ||
          !Step("/usr/sbin/ip link set " + BridgePort(i) + " master " + Bridge() + " up") ||
          !Step(In(i, "/usr/sbin/ip addr add " + address(i) + "/24 dev " + peer)) ||
          !Step(In(i, "/usr/sbin/ip link set " + peer + " up")) || !Step(In(i, "/usr/sbin/ip link set lo up"))) {
        return false;
      }
      const fs::path conf = dir_ / ("sshd-" + std::to_string(i) + ".conf");
      std::ofstream(conf) << "ListenAddress " << address(i) << "\nPort 2222\nHostKey " << host_key.string()
                          << "\nAuthorizedKeysFile " << (dir_ / "user_key.pub").string()
                          << "\nPasswordAuthentication no\nKbdInteractiveAuthentication no\nUsePAM no\n"
                             "StrictModes no\nPermitRootLogin prohibit-password\nPidFile "
                          << (dir_ / ("sshd-" + std::to_string(i) + ".pid")).string() << "\n";
      if (!Step(In(i, "/usr/sbin/sshd -f " + conf.string() + " -E " + (dir_ / ("sshd-" + std::to_string(i) + ".log")).string()))) {
        return false;
      }
    }
    return true;
  }

  pid_t SshdPid(int i) const {
    std::ifstream in(dir_ / ("sshd-" + std::to_string(i) + ".pid"));
    pid_t p = 0;
    in >> p;
    return p;
  }

  void Remove() {
    for (int i = 0; i < hosts_; ++i) {
      if (const pid_t p = SshdPid(i); p > 0) kill(p, SIGTERM);
      // Anything of a test's own left in the namespace goes with it.
      for (pid_t p : Processes(i)) kill(p, SIGKILL);
      Shell("/usr/sbin/ip netns del " + ns(i));
      Shell("/usr/sbin/ip link del " + BridgePort(i));
    }
    Shell("/usr/sbin/ip link del " + Bridge());
    fs::remove_all(dir_);
  }

  // Namespaces and bridges "ftPID..." of test processes that are gone.
  static void RemoveStale() {
    std::istringstream in(Shell("/usr/sbin/ip -o link show type bridge; /usr/sbin/ip netns list").output);
    for (std::string line; std::getline(in, line);) {
      const size_t at = line.find("ft");
      if (at == std::string::npos) continue;
      size_t end = at + 2;
      while (end < line.size() && std::isdigit(static_cast<unsigned char>(line[end]))) ++end;
      if (end == at + 2) continue;
      const std::string prefix = line.substr(at, end - at);
      const pid_t pid = std::stoi(prefix.substr(2));
      if (pid == getpid() % 100000 || kill(pid, 0) == 0) continue;  // ours, or its owner lives
      for (char c = 'a'; c < 'a' + 8; ++c) {
        Shell("/usr/sbin/ip netns pids " + prefix + c + " | xargs -r kill -9; /usr/sbin/ip netns del " + prefix + c);
      }
      Shell("/usr/sbin/ip link del " + prefix + "br");
    }
  }

  std::string prefix_;
  int hosts_;
  fs::path dir_;
  std::string octet_;
  bool made_ = false;
  std::string error_;
};

}  // namespace flotilla::swarm_testing
